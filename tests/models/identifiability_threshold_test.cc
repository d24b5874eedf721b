// The identifiability threshold (framework/identifiability.h, 1e-3 on the
// smallest eigenvalue of the unit-diagonal Fisher information) measured on
// the documented weak recordings and on good ones: every weak case must
// fall at least a factor 10 below it and every good one at least a factor 10
// above, so that the verdict does not hinge on the exact value. The table
// printed here is docs/model.md's ("Is the recording good enough?").
//
// Weak: one 360 deg turn about body x only, or about z only (from level:
// gravity stays on z), simulated with MEMS-like noise; imucal's session with
// the gyroscope gain free (its turns are too few and too slow to separate G
// from D's rotation). Good: the poster's protocol (x, y, z turns) simulated
// with the same noise, and every bundled real log with its own config.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "apps/pemcal/commands.h"
#include "framework/identifiability.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

constexpr double kThreshold = kIdentifiabilityThreshold;

struct Case {
  const char* label;
  bool weak;
  std::string config;  ///< a config file (real logs) or "" (simulated: profile below)
  std::string profile;
  std::vector<std::string> extra_free;
};

// Smallest scaled eigenvalue of the estimate's Fisher information.
double SmallestScaledEigenvalue(const Case& c, const std::string& dir, std::string* status) {
  YAML::Node cfg;
  std::string data_path;
  if (c.config.empty()) {
    cfg = YAML::Load(
        "model: {name: accgyro, gravity: 9.81}\n"
        "simulation:\n  seed: 3\n  sample_rate_hz: 100\n"
        "  noise: {accelerometer_sigma: 0.02, gyroscope_sigma: 0.005}\n"
        "  truth: {accelerometer: {gain_misalignment: [[1.03, 0.01, -0.02], [0.0, 0.97, 0.03], "
        "[0.01, 0.0, 1.01]], bias: [0.1, -0.2, 0.15]}, gyroscope: {bias: [0.01, -0.02, 0.015]}}\n"
        "  profile: " +
        c.profile +
        "\n"
        "optimizer: {name: gauss_newton}\n");
    std::ofstream(dir + "/sim.yaml") << cfg << "\n";
    SimulateRequest sim;
    sim.config_path = dir + "/sim.yaml";
    sim.output_path = dir + "/sim.csv";
    SimulateCommand(sim, nullptr);
    data_path = sim.output_path;
    cfg.remove("simulation");
  } else {
    cfg = YAML::LoadFile(c.config);
    data_path =
        (std::filesystem::absolute(c.config).parent_path() / cfg["data"]["path"].as<std::string>())
            .string();
  }
  cfg["data"]["path"] = data_path;
  for (const std::string& b : c.extra_free) cfg["model"]["free"].push_back(b);
  std::ofstream(dir + "/run.yaml") << cfg << "\n";
  CalibrateRequest request;
  request.config_path = dir + "/run.yaml";
  request.output_path = dir + "/result.yaml";
  const CalibrationOutcome out = Calibrate(request, nullptr);
  *status = ToString(out.summary.termination);
  return out.identifiability.eigenvalues.minCoeff();
}

TEST(IdentifiabilityThreshold, SeparatesWeakFromGoodRecordingsByAFactorTen) {
  const std::string rest = "{rest: 3.0}";
  auto turn = [](const char* axis) {
    return std::string("{turn: ") + axis + ", angle_deg: 360, duration: 4.0}, {rest: 2.0}";
  };
  const std::vector<Case> cases = {
      {"x turn only (simulated)", true, "", "[" + rest + ", " + turn("x") + "]", {}},
      {"z turn only (simulated)", true, "", "[" + rest + ", " + turn("z") + "]", {}},
      {"imucal session, G free",
       true,
       "configs/real/imucal_ferraris.yaml",
       "",
       {"gyroscope.gain_misalignment", "gyroscope.bias"}},
      {"poster protocol (simulated)",
       false,
       "",
       "[" + rest + ", " + turn("x") + ", " + turn("y") + ", " + turn("z") + "]",
       {}},
      {"MPU-9150 #1 (configs/accgyro.yaml)", false, "configs/accgyro.yaml", "", {}},
      {"MPU-9150 #1, joint", false, "configs/accgyro_joint.yaml", "", {}},
      {"MPU-9150 #2", false, "configs/real/mpu9150_imu1.yaml", "", {}},
      {"MPU-9150 #3", false, "configs/real/mpu9150_imu2.yaml", "", {}},
      {"MPU-9150 #4", false, "configs/real/mpu9150_imu3.yaml", "", {}},
      {"MPU-9150 #5", false, "configs/real/mpu9150_imu4.yaml", "", {}},
      {"Xsens (imu_tk)", false, "configs/real/xsens.yaml", "", {}},
      {"imucal session (D, b_a)", false, "configs/real/imucal_ferraris.yaml", "", {}},
  };
  double weakest_good = 1e300, strongest_weak = 0.0;
  for (const Case& c : cases) {
    SCOPED_TRACE(c.label);
    const std::string dir = testing::MakeTempDir("threshold");
    std::string status;
    const double lambda = SmallestScaledEigenvalue(c, dir, &status);
    std::filesystem::remove_all(dir);
    std::printf("%-36s %-5s smallest scaled eigenvalue %.3g (%s)\n",
                c.label,
                c.weak ? "weak" : "good",
                lambda,
                status.c_str());
    if (c.weak) {
      strongest_weak = std::max(strongest_weak, lambda);
      EXPECT_LT(lambda, kThreshold / 10.0);
    } else {
      weakest_good = std::min(weakest_good, lambda);
      EXPECT_GT(lambda, kThreshold * 10.0);
    }
  }
  std::printf("largest weak %.3g, smallest good %.3g, threshold %.0e\n",
              strongest_weak,
              weakest_good,
              kThreshold);
}

}  // namespace
}  // namespace pemcal
