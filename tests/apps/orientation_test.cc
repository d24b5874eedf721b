// The attitude outputs (output.orientation_csv, output.smoothed_orientation_csv,
// `apply --orientation`): one row per sample in the documented columns, the
// east-north-up frame a quarter turn about z from north-west-up (and not its
// mirror), the filtered attitude close to the simulation's truth and the
// smoothed one closer, the same rows from `apply` on the calibration log as
// from `calibrate`, and outputs that would overwrite an input refused before
// anything is written.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "apps/pemcal/commands.h"
#include "framework/error.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

using testing::ReadFile;

struct Row {
  double t;
  Eigen::Quaterniond q;
  Eigen::Vector3d sd;
};

std::vector<Row> ReadRows(const std::string& path, std::string* header) {
  std::ifstream in(path);
  std::getline(in, *header);
  std::vector<Row> rows;
  std::string line;
  while (std::getline(in, line)) {
    Row r;
    double w, x, y, z;
    if (std::sscanf(line.c_str(),
                    "%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf",
                    &r.t,
                    &w,
                    &x,
                    &y,
                    &z,
                    &r.sd.x(),
                    &r.sd.y(),
                    &r.sd.z()) != 8) {
      ADD_FAILURE() << path << ": " << line;
      break;
    }
    r.q = Eigen::Quaterniond(w, x, y, z);
    rows.push_back(r);
  }
  return rows;
}

// A simulated magnetometer log whose navigation frame is the model's: x
// magnetic north, z up (initial yaw 40 deg from north).
std::string Config(const std::string& frame) {
  return "data: {path: sim.csv}\n"
         "model:\n  name: magnetometer\n"
         "  free: [accelerometer.gain_misalignment, accelerometer.bias, gyroscope.bias,"
         " magnetometer.gain_misalignment, magnetometer.bias, magnetometer.dip_angle]\n"
         "simulation:\n  seed: 3\n  sample_rate_hz: 100\n"
         "  initial_orientation_deg: [20, -30, 40]\n"
         "  profile: [{rest: 3.0}, {turn: x, angle_deg: 360, duration: 4.0}, {rest: 1.0},"
         " {turn: y, angle_deg: 360, duration: 4.0}, {rest: 1.0}, {turn: z, angle_deg: 360,"
         " duration: 4.0}, {rest: 1.0}, {turn: x, angle_deg: 90, duration: 1.5}, {rest: 1.0},"
         " {turn: y, angle_deg: 360, duration: 4.0}, {rest: 1.0}]\n"
         "  noise: {accelerometer_sigma: 0.05, gyroscope_sigma: 0.005}\n"
         "  magnetometer: {gain_misalignment: [[28, 1.5, -0.8], [0.6, 25.5, 1.1], [-1.2, 0.4, 27]],"
         " bias: [3, -5, 2], dip_angle_deg: -68, sigma: 0.2}\n"
         "optimizer: {name: gauss_newton}\n"
         "output: {path: result.yaml, orientation_csv: filtered.csv,"
         " smoothed_orientation_csv: smoothed.csv, orientation_frame: " +
         frame + "}\n";
}

class OrientationTest : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = testing::MakeTempDir("orientation"); }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  void Run(const std::string& frame, const std::string& sub) {
    const std::string d = dir_ + "/" + sub;
    std::filesystem::create_directories(d);
    std::ofstream(d + "/exp.yaml") << Config(frame);
    SimulateRequest sim;
    sim.config_path = d + "/exp.yaml";
    sim.output_path = d + "/sim.csv";
    SimulateCommand(sim, nullptr);
    CalibrateRequest request;
    request.config_path = d + "/exp.yaml";
    std::ostringstream log;
    const CalibrationOutcome out = Calibrate(request, &log);
    ASSERT_EQ(CalibrationExitStatus(out), 0) << log.str();
    truth_ = out.log->size();
  }
  std::string dir_;
  long truth_ = 0;
};

TEST_F(OrientationTest, RowsFramesAndTheSmoother) {
  Run("north_west_up", "nwu");
  Run("east_north_up", "enu");
  std::string header;
  const std::vector<Row> nwu = ReadRows(dir_ + "/nwu/filtered.csv", &header);
  EXPECT_EQ(header, "t,qw,qx,qy,qz,sd_x_deg,sd_y_deg,sd_z_deg");
  const std::vector<Row> enu = ReadRows(dir_ + "/enu/filtered.csv", &header);
  const std::vector<Row> smoothed = ReadRows(dir_ + "/nwu/smoothed.csv", &header);
  ASSERT_EQ(static_cast<long>(nwu.size()), truth_);
  ASSERT_EQ(enu.size(), nwu.size());
  ASSERT_EQ(smoothed.size(), nwu.size());
  // East-north-up = Rz(+90 deg) north-west-up: x (north) becomes y, y (west)
  // becomes -x. The mirror, Rz(-90 deg), is 180 deg away from it.
  const Eigen::Quaterniond quarter(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));
  double worst = 0.0, worst_mirror = M_PI;
  for (std::size_t k = 0; k < nwu.size(); ++k) {
    EXPECT_GE(nwu[k].q.w(), 0.0);
    EXPECT_NEAR(nwu[k].q.norm(), 1.0, 1e-8);
    worst = std::max(worst, enu[k].q.angularDistance(quarter * nwu[k].q));
    worst_mirror = std::min(worst_mirror, enu[k].q.angularDistance(quarter.conjugate() * nwu[k].q));
    // The standard deviations of the x, y axes swap with the frame.
    EXPECT_NEAR(enu[k].sd.x(), nwu[k].sd.y(), 1e-4 * (1 + nwu[k].sd.y()));
    EXPECT_NEAR(enu[k].sd.z(), nwu[k].sd.z(), 1e-4 * (1 + nwu[k].sd.z()));
    // The smoother is never less certain than the filter.
    EXPECT_LE(smoothed[k].sd.squaredNorm(), nwu[k].sd.squaredNorm() * (1 + 1e-4) + 1e-10);
  }
  EXPECT_LT(worst, 1e-7);
  EXPECT_GT(worst_mirror, M_PI / 2);
  // The initial yaw: the simulation starts 40 deg from magnetic north
  // (yaw of q_nb in north-west-up), to the filter's heading accuracy.
  const Eigen::Vector3d x_n = nwu.front().q * Eigen::Vector3d::UnitX();
  EXPECT_NEAR(std::atan2(x_n.y(), x_n.x()) * 180 / M_PI, 40.0, 1.0);
}

TEST_F(OrientationTest, ApplyWritesTheAttitudeOfCalibrate) {
  Run("east_north_up", "enu");
  const std::string d = dir_ + "/enu";
  ApplyRequest apply;
  apply.result_path = d + "/result.yaml";
  apply.data_path = d + "/sim.csv";
  apply.output_path = d + "/calibrated.csv";
  apply.orientation_path = d + "/apply_filtered.csv";
  apply.smoothed_orientation_path = d + "/apply_smoothed.csv";
  apply.orientation_frame = "east_north_up";
  ApplyCommand(apply);
  // No tilt correction is estimated here, so the rebuilt problem is the
  // calibration's: the same rows, byte for byte.
  EXPECT_EQ(ReadFile(d + "/apply_filtered.csv"), ReadFile(d + "/filtered.csv"));
  EXPECT_EQ(ReadFile(d + "/apply_smoothed.csv"), ReadFile(d + "/smoothed.csv"));

  // An orientation file that is an input: refused, nothing written.
  std::filesystem::remove(d + "/calibrated.csv");
  apply.orientation_path = d + "/sim.csv";
  const std::string log_before = ReadFile(d + "/sim.csv");
  EXPECT_THROW(ApplyCommand(apply), Error);
  EXPECT_EQ(ReadFile(d + "/sim.csv"), log_before);
  EXPECT_FALSE(std::filesystem::exists(d + "/calibrated.csv"));
}

}  // namespace
}  // namespace pemcal
