// The magnetometer model on real recordings with a motion-capture reference
// (data/broad, BROAD trials 01 and 33): configs/magnetometer.yaml calibrates
// the magnetometer and the gyroscope bias from the trial itself (the
// accelerometer held at the log's calibration), and the filtered (causal)
// attitude at the estimate is compared with the reference during motion
// with the dataset's error definitions. The dataset's own case study
// reports, for Madgwick's filter with its best parameter, 2.31 / 2.17 / 0.78
// deg (total / heading / inclination) on trial 01 and 7.09 / 5.12 / 4.91 on
// trial 33 (a magnet fixed 2 cm from the sensor for part of the trial).
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "apps/pemcal/commands.h"
#include "models/magnetometer/magnetometer_blocks.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

struct Reference {
  std::vector<Eigen::Quaterniond> q;
  std::vector<char> valid, moving;
};

Reference ReadReference(const std::string& path) {
  Reference r;
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);  // t,qw,qx,qy,qz,moving
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) f.push_back(cell);
    const bool ok = f.size() >= 6 && !f[1].empty();
    r.q.push_back(ok ? Eigen::Quaterniond(std::stod(f[1]), std::stod(f[2]), std::stod(f[3]),
                                          std::stod(f[4]))
                     : Eigen::Quaterniond::Identity());
    r.valid.push_back(ok);
    r.moving.push_back(f.size() >= 6 && f.back() == "1");
  }
  return r;
}

struct Rmse {
  double total = 0, heading = 0, inclination = 0, dip_deg = 0;
  bool converged = false;
};

Rmse CalibrateTrial(const std::string& trial) {
  const std::string dir = testing::MakeTempDir("broad");
  CalibrateRequest request;
  request.config_path = "configs/magnetometer.yaml";
  request.data_path = "data/broad/" + trial + ".csv";
  request.output_path = dir + "/result.yaml";
  request.report_path = "";  // none
  const CalibrationOutcome out = Calibrate(request, nullptr);
  Rmse r;
  r.converged = out.summary.termination == TerminationType::kConverged;
  std::vector<AttitudeSample> attitude;
  EXPECT_TRUE(out.problem->Attitude(out.theta, AttitudeEstimate::kFiltered, &attitude));
  const Reference ref = ReadReference("data/broad/" + trial + "_reference.csv");
  EXPECT_EQ(ref.q.size(), attitude.size());
  // North-west-up (the model's frame) to the reference's east-north-up.
  const Eigen::Quaterniond to_enu(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));
  int n = 0;
  for (std::size_t k = 0; k < attitude.size() && k < ref.q.size(); ++k) {
    if (!ref.valid[k] || !ref.moving[k]) continue;
    const Eigen::Quaterniond e = (to_enu * attitude[k].q) * ref.q[k].conjugate();
    const double w = e.w(), z = e.z();
    r.total += std::pow(2 * std::acos(std::min(1.0, std::abs(w))), 2);
    r.heading += std::pow(2 * std::atan(std::abs(z / w)), 2);
    r.inclination += std::pow(2 * std::acos(std::min(1.0, std::sqrt(w * w + z * z))), 2);
    ++n;
  }
  EXPECT_GT(n, 12000);  // most of the turns
  const double deg = 180.0 / M_PI;
  r.total = std::sqrt(r.total / n) * deg;
  r.heading = std::sqrt(r.heading / n) * deg;
  r.inclination = std::sqrt(r.inclination / n) * deg;
  r.dip_deg = out.theta[magnetometer::kDipOffset] * deg;
  std::filesystem::remove_all(dir);
  return r;
}

TEST(MagnetometerRealData, FilteredAttitudeOfBroadTrial01IsBelowMadgwicksError) {
  const Rmse r = CalibrateTrial("01_undisturbed_slow_rotation_A");
  EXPECT_TRUE(r.converged);
  RecordProperty("total_deg", std::to_string(r.total));
  // Measured 2.23 / 2.15 / 0.59 deg.
  EXPECT_LT(r.total, 2.31);
  EXPECT_LT(r.heading, 2.17);
  EXPECT_LT(r.inclination, 1.0);
  // The field it found: a dip of about 68 deg below the horizon (the
  // dataset's note on the local field).
  EXPECT_NEAR(r.dip_deg, -68.0, 3.0);
}

// The magnet: the start leaves its windows out and the disturbance gate sets
// its samples aside, so the heading rests on the gyroscope while it is
// there. (Without the gate: 2.09 deg, measured; the estimated magnetometer
// noise then grows to take the disturbed samples in. Freeing the
// accelerometer's D and b_a as well: 9.1 deg.)
TEST(MagnetometerRealData, WithAMagnetNearTheSensorTheErrorIsHalfMadgwicks) {
  const Rmse r = CalibrateTrial("33_disturbed_attached_magnet_2cm");
  EXPECT_TRUE(r.converged);
  RecordProperty("total_deg", std::to_string(r.total));
  // Measured 2.29 / 1.75 / 1.48 deg; half of Madgwick's total is 3.55.
  EXPECT_LT(r.total, 7.09 / 2);
  EXPECT_LT(r.heading, 5.12);
  EXPECT_LT(r.inclination, 4.91);
  EXPECT_NEAR(r.dip_deg, -68.0, 3.0);
}

}  // namespace
}  // namespace pemcal
