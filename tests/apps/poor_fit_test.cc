// Exit status 7 (apps/pemcal/exit_status.h): a converged calibration whose
// fit the misfit gate (framework/model_fit.h) calls poor is not a success
// unless accepted (output.accept_poor_fit, --accept-poor-fit). The program
// end to end on simulated logs, and the precedence of the statuses.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <yaml-cpp/yaml.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "apps/pemcal/exit_status.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

struct CommandRun {
  int status = -1;
  std::string err;
};

class PoorFitCli : public ::testing::Test {
 protected:
  void SetUp() override {
    const char* bin = std::getenv("PEMCAL_BINARY");
    binary_ = bin ? bin : "build/pemcal";
    dir_ = testing::MakeTempDir("poor_fit");
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  CommandRun Pemcal(const std::string& args) {
    const std::string err = dir_ + "/stderr.txt";
    const std::string cmd = binary_ + " " + args + " >/dev/null 2>" + err + " </dev/null";
    CommandRun r;
    const int raw = std::system(cmd.c_str());
    r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
    std::ifstream in(err);
    std::stringstream ss;
    ss << in.rdbuf();
    r.err = ss.str();
    return r;
  }
  // A simulated log calibrated with D and b_a free (the model's default).
  // hand: the sensor 0.17 m from the centre of smooth turns, with noise
  // small enough for the hand's acceleration (alpha x r + omega x (omega x
  // r)), which the model lacks, to dominate the innovations. Measured:
  // mean NIS 174 (poor above 9: 19x the gate) and a whitened-innovation
  // autocorrelation of 0.987 (poor above 0.5). Without it: mean NIS 3.01,
  // autocorrelation 0.065, "good".
  std::string Config(bool hand,
                     const std::string& output_keys = "",
                     const std::string& model_keys = "") {
    const std::string path = dir_ + (hand ? "/hand.yaml" : "/clean.yaml");
    std::ofstream(path)
        << "data:\n  path: sim.csv\n"
           "model:\n  name: accgyro\n  gravity: 9.81\n"
        << model_keys << "simulation:\n  seed: 4\n  initial_orientation_deg: [10, -20, 0]\n"
        << (hand ? "  noise: {accelerometer_sigma: 0.02, gyroscope_sigma: 0.005}\n"
                   "  turn_shape: smooth\n  lever_arm_m: [0.1, -0.1, 0.1]\n"
                 : "")
        << "  truth:\n    accelerometer:\n"
           "      gain_misalignment: [[1.03, 0.01, -0.02], [0.0, 0.97, 0.03], [0.01, 0.0, 1.01]]\n"
           "      bias: [0.1, -0.2, 0.15]\n"
           "optimizer:\n  name: gauss_newton\n"
           "output:\n  path: result.yaml\n"
        << output_keys;
    return path;
  }
  // The config, with its log simulated.
  std::string Simulated(const std::string& config) {
    EXPECT_EQ(Pemcal("simulate " + config + " --output " + dir_ + "/sim.csv").status, 0);
    return config;
  }
  YAML::Node ModelFit() {
    return YAML::LoadFile(dir_ + "/result.yaml")["diagnostics"]["model_fit"];
  }
  std::string binary_, dir_;
};

TEST_F(PoorFitCli, HandAccelerationTheModelLacksExitsSevenWithTheResultWritten) {
  const CommandRun r = Pemcal("calibrate " + Simulated(Config(true)));
  EXPECT_EQ(r.status, kExitPoorFit) << r.err;
  ASSERT_TRUE(std::filesystem::exists(dir_ + "/result.yaml")) << r.err;
  const YAML::Node fit = ModelFit();
  EXPECT_EQ(fit["verdict"].as<std::string>(), "poor");
  EXPECT_FALSE(fit["accepted"].as<bool>());
  EXPECT_FALSE(fit["reason"].as<std::string>().empty());
  EXPECT_FALSE(fit["to_try"].as<std::string>().empty());
  EXPECT_EQ(YAML::LoadFile(dir_ + "/result.yaml")["status"].as<std::string>(), "converged");
  // The last line of stderr: why, what to try and how to accept it.
  const std::string last = r.err.substr(r.err.rfind('\n', r.err.size() - 2) + 1);
  EXPECT_NE(last.find("the fit is poor (exit status 7)"), std::string::npos) << last;
  EXPECT_NE(last.find(fit["reason"].as<std::string>()), std::string::npos) << last;
  EXPECT_NE(last.find("To try: " + fit["to_try"].as<std::string>()), std::string::npos) << last;
  EXPECT_NE(last.find("--accept-poor-fit"), std::string::npos) << last;
  EXPECT_NE(last.find("output.accept_poor_fit: true"), std::string::npos) << last;
}

// Accepted, the status is what it would be without the gate: this log's
// estimate is identifiable (smallest scaled eigenvalue 0.18 against the
// threshold 0.001), so 0.
TEST_F(PoorFitCli, TheFlagAcceptsIt) {
  const CommandRun r = Pemcal("calibrate " + Simulated(Config(true)) + " --accept-poor-fit");
  EXPECT_EQ(r.status, 0) << r.err;
  const YAML::Node fit = ModelFit();
  EXPECT_EQ(fit["verdict"].as<std::string>(), "poor");
  EXPECT_TRUE(fit["accepted"].as<bool>());
  EXPECT_NE(r.err.find("warning: the model does not describe this log well (accepted"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(r.err.find("exit status 7"), std::string::npos) << r.err;
}

TEST_F(PoorFitCli, TheConfigKeyAcceptsIt) {
  const CommandRun r = Pemcal("calibrate " + Simulated(Config(true, "  accept_poor_fit: true\n")));
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(ModelFit()["accepted"].as<bool>());
  // false is the default: the same as leaving the key out.
  EXPECT_EQ(Pemcal("calibrate " + Simulated(Config(true, "  accept_poor_fit: false\n"))).status,
            kExitPoorFit);
}

// The gate is not simply always on: the same protocol without the hand's
// acceleration is "good" and exits 0, without an `accepted` key.
TEST_F(PoorFitCli, ACleanLogExitsZero) {
  const CommandRun r = Pemcal("calibrate " + Simulated(Config(false)));
  EXPECT_EQ(r.status, 0) << r.err;
  const YAML::Node fit = ModelFit();
  EXPECT_EQ(fit["verdict"].as<std::string>(), "good");
  EXPECT_FALSE(fit["accepted"].IsDefined());
  EXPECT_EQ(r.err.find("the fit is poor"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("does not describe"), std::string::npos) << r.err;
}

TEST_F(PoorFitCli, ABadValueIsBadInput) {
  const CommandRun r =
      Pemcal("calibrate " + Simulated(Config(true, "  accept_poor_fit: sometimes\n")));
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("output.accept_poor_fit"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("expected true or false"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/result.yaml"));
}

// `pemcal experiment` records for each run what `pemcal calibrate` would
// exit with: 7 for these runs (mean NIS 170-180 on each seed), with the
// estimate kept in the row (a poor fit is still an estimate).
TEST_F(PoorFitCli, AnExperimentRecordsSevenPerRun) {
  const std::string config =
      Config(true,
             "experiment:\n  runs: 2\n  seed: 1\n  output: mc\n",
             "  free: [accelerometer.gain_misalignment, accelerometer.bias]\n");
  ASSERT_EQ(Pemcal("experiment " + config).status, 0);
  std::ifstream csv(dir_ + "/mc.csv");
  std::string line;
  std::getline(csv, line);
  ASSERT_EQ(line.rfind("index,seed,status,exit_status,", 0), 0u) << line;
  int rows = 0;
  while (std::getline(csv, line)) {
    ++rows;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) cells.push_back(cell);
    ASSERT_GT(cells.size(), 4u) << line;
    EXPECT_EQ(cells[2], "converged") << line;
    EXPECT_EQ(cells[3], "7") << line;
    EXPECT_FALSE(cells[4].empty()) << line;  // the first estimate
  }
  EXPECT_EQ(rows, 2);
}

// The precedence of exit_status.h: not converged (4, 5) first, then 7,
// then 3 and 0; accepted, the status is the one without the gate.
TEST(CalibrationExitStatus, Precedence) {
  using T = TerminationType;
  for (const bool identifiable : {true, false}) {
    for (const bool accepted : {true, false}) {
      EXPECT_EQ(CalibrationExitStatus(T::kMaxIterations, identifiable, true, accepted),
                kExitMaxIterations);
      EXPECT_EQ(CalibrationExitStatus(T::kStalled, identifiable, true, accepted), kExitStalled);
    }
    EXPECT_EQ(CalibrationExitStatus(T::kConverged, identifiable, true, false), kExitPoorFit);
  }
  EXPECT_EQ(CalibrationExitStatus(T::kConverged, true, true, true), 0);
  EXPECT_EQ(CalibrationExitStatus(T::kConverged, false, true, true), kExitNotIdentifiable);
  EXPECT_EQ(CalibrationExitStatus(T::kConverged, true, false, false), 0);
  EXPECT_EQ(CalibrationExitStatus(T::kConverged, false, false, false), kExitNotIdentifiable);
  EXPECT_EQ(CalibrationExitStatus(T::kNumericalFailure, true, false, false), kExitNumericalFailure);
}

}  // namespace
}  // namespace pemcal
