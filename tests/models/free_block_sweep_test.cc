// Every combination of free blocks on every bundled log ends as listed.
//
// For each log (the bundled MPU-9150 example with configs/accgyro.yaml,
// every real log with its own config in configs/real/, and one simulated log
// of the poster's protocol with configs/accgyro_sim.yaml), D and b_a are
// freed with each of the 8 subsets of {gyroscope bias}, {gyroscope gain}
// and {both noise covariances}: 64 runs, 21 s of CPU in all (the Xsens log
// with the noise free, 28-34 iterations, is 6 s of them). Every run must
// report `converged`, and the scaled gradient recomputed here from the
// objective at the returned estimate must be below the tolerance (the defect
// this guards: "converged after 2 iterations" on a cost decrease alone,
// gradient 5e38). Its exit status must be the one of the table kLogs: 0, or
// 3 (not identifiable) with the gyroscope gain among the weak directions
// named, on imucal's session (every turn about the vertical) and the
// simulated poster log with G free: 8 of the 64. A run that stops early
// (max_iterations, stalled: exit 4 / 5) or is refused fails. A poor fit is
// accepted (output.accept_poor_fit), so the status is never 7 here.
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
#include "framework/identifiability.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

struct SweepLog {
  const char* label;
  const char* config;  ///< relative to the repository root
  bool simulate;       ///< simulate the config's log first (then --data)
  /// The exit status of each subset, indexed by the mask of the test (1: b_g,
  /// 2: G, 4: the noise covariances; D and b_a always free). As measured.
  int exit_status[8];
};

const SweepLog kLogs[] = {
    // exit_status: D,b_a; +b_g; +G; +b_g,G; then the same four with the noise free.
    {"mpu9150_imu0", "configs/accgyro.yaml", false, {0, 0, 0, 0, 0, 0, 0, 0}},
    {"mpu9150_imu1", "configs/real/mpu9150_imu1.yaml", false, {0, 0, 0, 0, 0, 0, 0, 0}},
    {"mpu9150_imu2", "configs/real/mpu9150_imu2.yaml", false, {0, 0, 0, 0, 0, 0, 0, 0}},
    {"mpu9150_imu3", "configs/real/mpu9150_imu3.yaml", false, {0, 0, 0, 0, 0, 0, 0, 0}},
    {"mpu9150_imu4", "configs/real/mpu9150_imu4.yaml", false, {0, 0, 0, 0, 0, 0, 0, 0}},
    {"xsens", "configs/real/xsens.yaml", false, {0, 0, 0, 0, 0, 0, 0, 0}},
    {"imucal_ferraris", "configs/real/imucal_ferraris.yaml", false, {0, 0, 3, 3, 0, 0, 3, 3}},
    {"poster_simulated", "configs/accgyro_sim.yaml", true, {0, 0, 3, 3, 0, 0, 3, 3}},
};

std::ostream& operator<<(std::ostream& out, const SweepLog& l) { return out << l.label; }

// One test per log and noise choice, so that ctest spreads them over the
// cores: the 4 subsets of {b_g} x {G}, with the noise covariances fixed (from
// the rests) or free.
class FreeBlockSweep : public ::testing::TestWithParam<std::tuple<SweepLog, bool>> {};

TEST_P(FreeBlockSweep, EveryCombinationEndsAsListed) {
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
  for (int mask = noise_free ? 4 : 0; mask < (noise_free ? 8 : 4); ++mask) {
    std::vector<std::string> free = {"accelerometer.gain_misalignment", "accelerometer.bias"};
    std::string label = "D,b_a";
    if (mask & 1) free.push_back("gyroscope.bias"), label += ",b_g";
    if (mask & 2) free.push_back("gyroscope.gain_misalignment"), label += ",G";
    if (mask & 4) {
      for (const char* b : {"accelerometer.noise_log_sd",
                            "accelerometer.noise_cholesky_offdiag",
                            "gyroscope.noise_log_sd",
                            "gyroscope.noise_cholesky_offdiag"}) {
        free.push_back(b);
      }
      label += ",noise";
    }
    SCOPED_TRACE(label);
    YAML::Node cfg = YAML::Clone(base);
    cfg["model"]["free"] = free;
    cfg["data"]["path"] = data_path;
    cfg.remove("simulation");
    // The sweep is about convergence and identifiability, not the misfit
    // gate: some subsets hold the noise at the rests' values and fit the
    // hand-held turns poorly (mpu9150_imu0 and xsens with the noise fixed,
    // exit 7 otherwise), which tests/apps/poor_fit_test.cc covers.
    cfg["output"]["accept_poor_fit"] = true;
    const std::string config_path = dir + "/sweep.yaml";
    {
      std::ofstream out(config_path);
      out << cfg << "\n";
    }
    CalibrateRequest request;
    request.config_path = config_path;
    request.output_path = dir + "/result.yaml";
    std::filesystem::remove(*request.output_path);
    const int expected = log.exit_status[mask];
    const auto start = std::chrono::steady_clock::now();
    try {
      const CalibrationOutcome out = Calibrate(request, nullptr);
      const double seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const Summary& s = out.summary;
      const int status = CalibrationExitStatus(out);
      std::printf("%-16s %-22s %-15s exit %d  nu %.2e  %3d iterations  %6.2f s\n",
                  log.label,
                  label.c_str(),
                  ToString(s.termination).c_str(),
                  status,
                  s.scaled_gradient,
                  s.iterations,
                  seconds);
      std::fflush(stdout);
      ASSERT_TRUE(std::filesystem::exists(*request.output_path));
      EXPECT_EQ(status, expected) << s.BriefReport();
      ASSERT_TRUE(s.IsConverged()) << s.BriefReport();
      // The claim, checked independently of the optimizer's bookkeeping.
      const auto objective = out.problem->MakeObjective(DerivativeMethod::kAutoDiff);
      const Eigen::VectorXd x = out.problem->layout().FreeValues(out.theta);
      double cost;
      Eigen::VectorXd g;
      Eigen::MatrixXd fisher;
      ASSERT_TRUE(objective->Evaluate(x, &cost, &g, &fisher));
      EXPECT_LE(ScaledGradient(g, fisher), s.scaled_gradient_tolerance) << s.BriefReport();
      EXPECT_EQ(out.identifiability.identifiable, expected == 0);
      if (expected == kExitNotIdentifiable) {
        // The weak directions are named, and the gyroscope gain is among them.
        ASSERT_FALSE(out.identifiability.weak.empty());
        bool names_gain = false;
        for (const WeakDirection& w : out.identifiability.weak) {
          for (const auto& entry : w.involved) {
            names_gain |= entry.first.find("gyroscope.gain") != std::string::npos;
          }
        }
        EXPECT_TRUE(names_gain);
      }
    } catch (const Error& e) {
      ADD_FAILURE() << "refused (exit " << e.exit_status() << "): " << e.what();
    }
  }
  std::filesystem::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(BundledLogs,
                         FreeBlockSweep,
                         ::testing::Combine(::testing::ValuesIn(kLogs), ::testing::Bool()),
                         [](const ::testing::TestParamInfo<std::tuple<SweepLog, bool>>& info) {
                           return std::string(std::get<0>(info.param).label) +
                                  (std::get<1>(info.param) ? "_noise_free" : "_noise_fixed");
                         });

}  // namespace
}  // namespace pemcal
