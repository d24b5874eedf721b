// Every combination of free blocks on every bundled log ends honestly.
//
// For each log (the bundled MPU-9150 example with configs/accgyro.yaml,
// every real log with its own config in configs/real/, and one simulated log
// of the poster's protocol with configs/accgyro_sim.yaml), D and b_a are
// freed with each of the 8 subsets of {gyroscope bias}, {gyroscope gain}
// and {both noise covariances}. About 4 minutes of CPU in all (the Xsens log
// with the noise free is 1.5 of them); under 2 minutes with ctest -j 2. Each run must either
//   * report `converged`, and then the scaled gradient recomputed here from
//     the objective at the returned estimate is below the tolerance, and the
//     exit status is 0 or 3; or
//   * report max_iterations / stalled with a reason and exit status 4 / 5; or
//   * refuse with an Error that says why (no result file).
// None may report `converged` with a large gradient (the defect this guards:
// "converged after 2 iterations" on a cost decrease alone, gradient 5e38).
#include <gtest/gtest.h>

#include <yaml-cpp/yaml.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <tuple>
#include <vector>

#include "apps/pemcal/commands.h"
#include "framework/error.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

struct SweepLog {
  const char* label;
  const char* config;  ///< relative to the repository root
  bool simulate;       ///< simulate the config's log first (then --data)
};

const SweepLog kLogs[] = {
    {"mpu9150_imu0", "configs/accgyro.yaml", false},
    {"mpu9150_imu1", "configs/real/mpu9150_imu1.yaml", false},
    {"mpu9150_imu2", "configs/real/mpu9150_imu2.yaml", false},
    {"mpu9150_imu3", "configs/real/mpu9150_imu3.yaml", false},
    {"mpu9150_imu4", "configs/real/mpu9150_imu4.yaml", false},
    {"xsens", "configs/real/xsens.yaml", false},
    {"imucal_ferraris", "configs/real/imucal_ferraris.yaml", false},
    {"poster_simulated", "configs/accgyro_sim.yaml", true},
};

std::ostream& operator<<(std::ostream& out, const SweepLog& l) { return out << l.label; }

// One test per log and noise choice, so that ctest spreads them over the
// cores: the 4 subsets of {b_g} x {G}, with the noise covariances fixed (from
// the rests) or free.
class FreeBlockSweep : public ::testing::TestWithParam<std::tuple<SweepLog, bool>> {};

TEST_P(FreeBlockSweep, EveryCombinationConvergesOrSaysWhy) {
  const SweepLog& log = std::get<0>(GetParam());
  const bool noise_free = std::get<1>(GetParam());
  const std::string dir = testing::MakeTempDir("sweep");
  const std::filesystem::path config_dir = std::filesystem::absolute(log.config).parent_path();
  YAML::Node base = YAML::LoadFile(log.config);
  std::string data_path;
  if (log.simulate) {
    SimulateRequest sim;
    sim.config_path = log.config;
    sim.output_path = dir + "/sim.csv";
    SimulateCommand(sim, nullptr);
    data_path = sim.output_path;
  } else {
    data_path = (config_dir / base["data"]["path"].as<std::string>()).string();
  }
  int converged = 0, stopped = 0, refused = 0;
  for (int mask = noise_free ? 4 : 0; mask < (noise_free ? 8 : 4); ++mask) {
    std::vector<std::string> free = {"accelerometer.gain_misalignment", "accelerometer.bias"};
    std::string label = "D,b_a";
    if (mask & 1) free.push_back("gyroscope.bias"), label += ",b_g";
    if (mask & 2) free.push_back("gyroscope.gain_misalignment"), label += ",G";
    if (mask & 4) {
      for (const char* b : {"accelerometer.noise_log_sd", "accelerometer.noise_cholesky_offdiag",
                            "gyroscope.noise_log_sd", "gyroscope.noise_cholesky_offdiag"}) {
        free.push_back(b);
      }
      label += ",noise";
    }
    SCOPED_TRACE(label);
    YAML::Node cfg = YAML::Clone(base);
    cfg["model"]["free"] = free;
    cfg["data"]["path"] = data_path;
    cfg.remove("simulation");
    const std::string config_path = dir + "/sweep.yaml";
    {
      std::ofstream out(config_path);
      out << cfg << "\n";
    }
    CalibrateRequest request;
    request.config_path = config_path;
    request.output_path = dir + "/result.yaml";
    std::filesystem::remove(*request.output_path);
    const auto start = std::chrono::steady_clock::now();
    try {
      const CalibrationOutcome out = Calibrate(request, nullptr);
      const double seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const Summary& s = out.summary;
      const int status = CalibrationExitStatus(out);
      ASSERT_TRUE(std::filesystem::exists(*request.output_path));
      if (s.IsConverged()) {
        ++converged;
        // The claim, checked independently of the optimizer's bookkeeping.
        const auto objective = out.problem->MakeObjective(DerivativeMethod::kAutoDiff);
        const Eigen::VectorXd x = out.problem->layout().FreeValues(out.theta);
        double cost;
        Eigen::VectorXd g;
        Eigen::MatrixXd fisher;
        ASSERT_TRUE(objective->Evaluate(x, &cost, &g, &fisher));
        EXPECT_LE(ScaledGradient(g, fisher), s.scaled_gradient_tolerance) << s.BriefReport();
        EXPECT_TRUE(status == 0 || status == kExitNotIdentifiable) << status;
      } else {
        ++stopped;
        EXPECT_TRUE(s.termination == TerminationType::kMaxIterations ||
                    s.termination == TerminationType::kStalled)
            << s.BriefReport();
        EXPECT_GT(s.scaled_gradient, s.scaled_gradient_tolerance) << s.BriefReport();
        EXPECT_FALSE(s.message.empty());
        EXPECT_EQ(status, s.termination == TerminationType::kMaxIterations ? kExitMaxIterations
                                                                           : kExitStalled);
        EXPECT_FALSE(out.identifiability.identifiable);
      }
      std::printf("%-16s %-22s %-15s exit %d  nu %.2e  %3d iterations  %6.2f s\n", log.label,
                  label.c_str(), ToString(s.termination).c_str(), status, s.scaled_gradient,
                  s.iterations, seconds);
    } catch (const Error& e) {
      ++refused;
      EXPECT_NE(e.exit_status(), 0);
      EXPECT_GT(std::string(e.what()).size(), 20u);
      EXPECT_FALSE(std::filesystem::exists(*request.output_path));
      std::printf("%-16s %-22s refused (exit %d): %s\n", log.label, label.c_str(),
                  e.exit_status(), e.what());
    }
    std::fflush(stdout);
  }
  std::printf("%s (noise %s): %d converged, %d stopped early, %d refused\n", log.label,
              noise_free ? "free" : "fixed", converged, stopped, refused);
  std::filesystem::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(BundledLogs, FreeBlockSweep,
                         ::testing::Combine(::testing::ValuesIn(kLogs), ::testing::Bool()),
                         [](const ::testing::TestParamInfo<std::tuple<SweepLog, bool>>& info) {
                           return std::string(std::get<0>(info.param).label) +
                                  (std::get<1>(info.param) ? "_noise_free" : "_noise_fixed");
                         });

}  // namespace
}  // namespace pemcal
