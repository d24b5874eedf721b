// The magnetometer model on real recordings with a motion-capture reference
// (data/broad, BROAD trials 01, 07 and 33, every bundled trial): configs/magnetometer.yaml
// calibrates the magnetometer and the gyroscope bias from the trial itself (the accelerometer held
// at the log's calibration), and the filtered (causal) attitude at the estimate is compared with
// the reference during motion with the dataset's error definitions. The dataset's own case study
// reports, for Madgwick's filter with its best parameter, 2.31 / 2.17 / 0.78
// deg (total / heading / inclination) on trial 01, 5.00 / 4.33 / 2.50 on
// trial 07 and 7.09 / 5.12 / 4.91 on trial 33 (a magnet fixed 2 cm from the
// sensor for part of the trial).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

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
  std::getline(in, line);  // t,qw,qx,qy,qz,moving,px,py,pz
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) f.push_back(cell);
    const bool ok = f.size() >= 6 && !f[1].empty();
    r.q.push_back(
        ok ? Eigen::Quaterniond(std::stod(f[1]), std::stod(f[2]), std::stod(f[3]), std::stod(f[4]))
           : Eigen::Quaterniond::Identity());
    r.valid.push_back(ok);
    r.moving.push_back(f.size() >= 6 && f[5] == "1");
  }
  return r;
}

struct Rmse {
  double total = 0, heading = 0, inclination = 0;
};

// RMSE (deg) of an attitude in the model's north-west-up frame against the
// reference (east-north-up) during motion.
Rmse Compare(const std::vector<AttitudeSample>& attitude, const Reference& ref) {
  EXPECT_EQ(ref.q.size(), attitude.size());
  const Eigen::Quaterniond to_enu(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));
  Rmse r;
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
  return r;
}

struct Trial {
  Rmse filtered, smoothed;
  double dip_deg = 0;
  bool converged = false;
};

Trial CalibrateTrial(const std::string& trial) {
  const std::string dir = testing::MakeTempDir("broad");
  CalibrateRequest request;
  request.config_path = "configs/magnetometer.yaml";
  request.data_path = "data/broad/" + trial + ".csv";
  request.output_path = dir + "/result.yaml";
  request.report_path = "";  // none
  const CalibrationOutcome out = Calibrate(request, nullptr);
  Trial t;
  t.converged = out.summary.termination == TerminationType::kConverged;
  const Reference ref = ReadReference("data/broad/" + trial + "_reference.csv");
  std::vector<AttitudeSample> attitude;
  EXPECT_TRUE(out.problem->Attitude(out.theta, AttitudeEstimate::kFiltered, &attitude));
  t.filtered = Compare(attitude, ref);
  EXPECT_TRUE(out.problem->Attitude(out.theta, AttitudeEstimate::kSmoothed, &attitude));
  t.smoothed = Compare(attitude, ref);
  t.dip_deg = out.theta[magnetometer::kDipOffset] * 180.0 / M_PI;
  std::filesystem::remove_all(dir);
  for (const auto& [name, r] : {std::pair{"filtered", t.filtered}, {"smoothed", t.smoothed}}) {
    ::testing::Test::RecordProperty(std::string(name) + "_deg",
                                    std::to_string(r.total) + " / " + std::to_string(r.heading) +
                                        " / " + std::to_string(r.inclination));
  }
  ::testing::Test::RecordProperty("dip_deg", std::to_string(t.dip_deg));
  return t;
}

// Each figure of docs/results.md's table ("BROAD with the magnetometer") is
// asserted at 1.2x its measured value (total / heading / inclination, deg),
// and against the dataset's Madgwick figure where the table says it is
// below it. The smoothed (RTS) attitude: better inclination than the
// filtered one, worse heading, on every trial.
void ExpectBelow(const Rmse& r, double total, double heading, double inclination) {
  EXPECT_LT(r.total, 1.2 * total);
  EXPECT_LT(r.heading, 1.2 * heading);
  EXPECT_LT(r.inclination, 1.2 * inclination);
}
void ExpectSmoothedTradesHeadingForInclination(const Trial& t) {
  EXPECT_LT(t.smoothed.inclination, t.filtered.inclination);
  EXPECT_GT(t.smoothed.heading, t.filtered.heading);
}

TEST(MagnetometerRealData, FilteredAttitudeOfBroadTrial01IsBelowMadgwicksError) {
  const Trial t = CalibrateTrial("01_undisturbed_slow_rotation_A");
  EXPECT_TRUE(t.converged);
  // Measured 2.23 / 2.15 / 0.59 filtered, 4.30 / 4.27 / 0.45 smoothed;
  // Madgwick 2.31 / 2.17 / 0.78.
  ExpectBelow(t.filtered, 2.23, 2.15, 0.59);
  ExpectBelow(t.smoothed, 4.30, 4.27, 0.45);
  EXPECT_LT(t.filtered.total, 2.31);
  EXPECT_LT(t.filtered.heading, 2.17);
  EXPECT_LT(t.filtered.inclination, 0.78);
  ExpectSmoothedTradesHeadingForInclination(t);
  // The field it found: the dataset's note on the local field says a dip
  // of about 68 deg below the horizon; measured -69.4 deg here (-69.9 on
  // trial 07, -69.1 on 33). Each trial within 1.5x its measured distance.
  EXPECT_NEAR(t.dip_deg, -68.0, 1.5 * 1.40);
}

// Fast turns (to 25 rad/s): the heading and the total still below
// Madgwick's, the inclination not (Madgwick 2.50).
TEST(MagnetometerRealData, FastRotationOfBroadTrial07IsBelowMadgwicksTotalAndHeading) {
  const Trial t = CalibrateTrial("07_undisturbed_fast_rotation_B");
  EXPECT_TRUE(t.converged);
  // Measured 4.32 / 2.66 / 3.41 filtered, 4.25 / 2.85 / 3.14 smoothed;
  // Madgwick 5.00 / 4.33 / 2.50.
  ExpectBelow(t.filtered, 4.32, 2.66, 3.41);
  ExpectBelow(t.smoothed, 4.25, 2.85, 3.14);
  EXPECT_LT(t.filtered.total, 5.00);
  EXPECT_LT(t.filtered.heading, 4.33);
  ExpectSmoothedTradesHeadingForInclination(t);
  EXPECT_NEAR(t.dip_deg, -68.0, 1.5 * 1.91);
}

// The magnet: the start leaves its windows out and the disturbance gate sets
// its samples aside, so the heading rests on the gyroscope while it is
// there. (Without the gate: 2.09 deg, measured; the estimated magnetometer
// noise then grows to take the disturbed samples in. Freeing the
// accelerometer's D and b_a as well: 9.1 deg.)
TEST(MagnetometerRealData, WithAMagnetNearTheSensorTheErrorIsHalfMadgwicks) {
  const Trial t = CalibrateTrial("33_disturbed_attached_magnet_2cm");
  EXPECT_TRUE(t.converged);
  // Measured 2.29 / 1.75 / 1.48 filtered, 3.86 / 3.73 / 1.00 smoothed;
  // Madgwick 7.09 / 5.12 / 4.91, half of its total 3.55.
  ExpectBelow(t.filtered, 2.29, 1.75, 1.48);
  ExpectBelow(t.smoothed, 3.86, 3.73, 1.00);
  EXPECT_LT(t.filtered.total, 7.09 / 2);
  ExpectSmoothedTradesHeadingForInclination(t);
  EXPECT_NEAR(t.dip_deg, -68.0, 1.5 * 1.09);
}

}  // namespace
}  // namespace pemcal
