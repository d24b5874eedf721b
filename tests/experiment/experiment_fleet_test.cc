// `pemcal experiment` with experiment.kind: fleet and compare, in-process:
// a fleet of simulated logs and one broken log (a row with its exit status
// and message; the others have results and rows), the same table for any
// thread count and sharding; a comparison of two backends over simulated
// runs, one row per (run, backend), the same but for the wall times.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include "apps/pemcal/commands.h"
#include "apps/pemcal/experiment.h"
#include "framework/config.h"
#include "framework/error.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

// A short protocol (12.5 s at 100 Hz) with a random D, b_a and b_g per seed.
constexpr const char* kSimulation =
    "simulation:\n  profile:\n    - {rest: 1.5}\n"
    "    - {turn: x, angle_deg: 360, duration: 3.0}\n    - {rest: 1.0}\n"
    "    - {turn: y, angle_deg: 360, duration: 3.0}\n    - {rest: 1.0}\n"
    "    - {turn: z, angle_deg: 360, duration: 3.0}\n    - {rest: 1.0}\n"
    "  noise: {accelerometer_sigma: 0.1, gyroscope_sigma: 0.02}\n"
    "  random_truth: {gain_sigma: 0.01, acc_bias_sigma: 0.1, gyro_bias_sigma: 0.01}\n";
constexpr const char* kModel =
    "model:\n  name: accgyro\n  free: [accelerometer.gain_misalignment, accelerometer.bias]\n";

class ExperimentFleetTest : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = testing::MakeTempDir("experiment_fleet"); }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  // Three simulated logs (seeds 1, 2, 3) and a file that is no log.
  std::string FleetConfig() {
    const std::string sim = dir_ + "/sim.yaml";
    std::ofstream(sim) << kModel << kSimulation;
    std::filesystem::create_directories(dir_ + "/logs");
    for (int seed = 1; seed <= 3; ++seed) {
      SimulateRequest r;
      r.config_path = sim;
      r.output_path = dir_ + "/logs/unit" + std::to_string(seed) + ".csv";
      r.seed = seed;
      SimulateCommand(r, nullptr);
    }
    std::ofstream(dir_ + "/logs/broken.csv") << "this,is\nnot a log\n";
    const std::string path = dir_ + "/fleet.yaml";
    std::ofstream(path) << kModel << "data:\n  units: {accelerometer: m/s^2, gyroscope: rad/s}\n"
                        << "experiment:\n  kind: fleet\n  output: out/fleet\n  logs:\n"
                           "    - logs/unit1.csv\n    - {sensor: broken, path: logs/broken.csv}\n"
                           "    - {sensor: second, path: logs/unit2.csv, model: {gravity: 9.81}}\n"
                           "    - logs/unit3.csv\n";
    return path;
  }
  ExperimentOutcome Run(const std::string& config,
                        int threads,
                        Shard shard,
                        const std::string& prefix) {
    ExperimentRequest r;
    r.config_path = config;
    r.threads = threads;
    r.shard = shard;
    r.output_prefix = dir_ + "/" + prefix;
    return ExperimentCommand(r, nullptr);
  }
  // The CSV without its wall_time_s column (the one measured column).
  static std::string WithoutTimes(const std::string& csv) {
    const ExperimentTable t = ParseExperimentCsv(csv, "csv");
    std::string out;
    for (const ExperimentRow& r : t.rows) {
      out += std::to_string(r.index) + "," + std::to_string(r.seed) + "," + r.status;
      for (std::size_t i = 0; i < r.fields.size(); ++i) {
        if (t.columns[i] != "wall_time_s") out += "," + r.fields[i];
      }
      out += "\n";
    }
    return out;
  }
  std::string dir_;
};

int Col(const ExperimentTable& t, const std::string& name) {
  for (std::size_t i = 0; i < t.columns.size(); ++i) {
    if (t.columns[i] == name) return static_cast<int>(i);
  }
  ADD_FAILURE() << "no column " << name;
  return 0;
}

TEST_F(ExperimentFleetTest, BrokenLogIsARowAndTheOthersHaveResults) {
  const ExperimentOutcome out = Run(FleetConfig(), 2, {}, "one");
  ASSERT_EQ(out.table.rows.size(), 4u);
  const ExperimentTable& t = out.table;
  const int bias = Col(t, "accelerometer.bias[0]"), msg = Col(t, "message");
  const std::vector<std::string> sensors = {"unit1", "broken", "second", "unit3"};
  for (std::size_t i = 0; i < 4; ++i) {
    const ExperimentRow& r = t.rows[i];
    EXPECT_EQ(r.fields[0], sensors[i]);
    const std::string result = dir_ + "/one/" + sensors[i] + ".yaml";
    if (sensors[i] == "broken") {
      EXPECT_EQ(r.status, "error");
      EXPECT_EQ(r.exit_status, 2);  // bad input, as `pemcal calibrate` exits
      EXPECT_NE(r.fields[msg].find("broken.csv"), std::string::npos) << r.fields[msg];
      EXPECT_TRUE(r.fields[bias].empty());
      EXPECT_FALSE(std::filesystem::exists(result));
      continue;
    }
    EXPECT_EQ(r.status, "converged") << sensors[i] << ": " << r.fields[msg];
    EXPECT_EQ(r.fields[Col(t, "identifiable")], "1");
    // The row holds the result file's numbers (12 significant digits, as written).
    const ConfigNode written = ConfigNode::LoadFile(result);
    const Eigen::VectorXd b = written.Section("parameters")
                                  .Section("accelerometer")
                                  .GetVector("bias", Eigen::VectorXd(), 3);
    EXPECT_EQ(std::stod(r.fields[bias]), b[0]);
    EXPECT_FALSE(r.fields[bias + 1].empty());  // its standard error
    // Calibrated, |a| at rest is nearer g than raw.
    EXPECT_LT(std::stod(r.fields[Col(t, "rest_norm_rms_calibrated")]),
              std::stod(r.fields[Col(t, "rest_norm_rms_raw")]));
  }
  const std::string md = testing::ReadFile(out.markdown_path);
  EXPECT_NE(md.find("| second | converged | 0 |"), std::string::npos) << md;
  EXPECT_NE(md.find("- broken (logs/broken.csv): exit 2"), std::string::npos) << md;
}

TEST_F(ExperimentFleetTest, FleetTableIsTheSameForAnyThreadCountAndSharding) {
  const std::string config = FleetConfig();
  const ExperimentOutcome one = Run(config, 1, {}, "one");
  const std::string csv = testing::ReadFile(one.csv_path);
  const std::string md = testing::ReadFile(one.markdown_path);
  EXPECT_EQ(testing::ReadFile(Run(config, 2, {}, "two").csv_path), csv);
  MergeRequest merge;
  for (int i = 1; i <= 2; ++i) {
    const ExperimentOutcome part = Run(config, 2, {i, 2}, "shard" + std::to_string(i));
    for (const ExperimentRow& r : part.table.rows) EXPECT_EQ(r.index % 2, i - 1);
    merge.inputs.push_back(part.csv_path);
  }
  merge.output_prefix = dir_ + "/merged";
  const ExperimentOutcome merged = MergeCommand(merge, nullptr);
  EXPECT_EQ(testing::ReadFile(merged.csv_path), csv);
  EXPECT_EQ(testing::ReadFile(merged.markdown_path), md);
}

TEST_F(ExperimentFleetTest, FleetConfigProblemsNameTheirKeys) {
  const std::string path = dir_ + "/bad.yaml";
  std::ofstream(path) << kModel << "experiment:\n  kind: fleet\n  runs: 3\n  output: out/f\n"
                      << "  logs: \"nothing*.csv\"\n";
  try {
    Run(path, 1, {}, "bad");
    FAIL() << "no error";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("experiment.runs"), std::string::npos) << what;
    EXPECT_NE(what.find("matches no file"), std::string::npos) << what;
  }
}

TEST_F(ExperimentFleetTest, CompareGivesARowPerRunAndBackend) {
  const std::string path = dir_ + "/compare.yaml";
  std::ofstream(path) << kModel << kSimulation
                      << "experiment:\n  kind: compare\n  runs: 3\n  seed: 5\n  output: out/c\n"
                         "  optimizers:\n    - {name: gauss_newton}\n"
                         "    - {name: nlopt, algorithm: LD_LBFGS, label: lbfgs}\n";
  const ExperimentOutcome one = Run(path, 1, {}, "c1");
  const ExperimentTable& t = one.table;
  ASSERT_EQ(t.rows.size(), 6u);
  const int gap = Col(t, "cost_gap"), rms = Col(t, "rms_error.accelerometer.bias");
  for (const ExperimentRow& r : t.rows) {
    EXPECT_EQ(r.fields[0], std::to_string(r.index / 2));
    EXPECT_EQ(r.fields[2], r.index % 2 ? "lbfgs" : "gauss_newton");
    EXPECT_EQ(r.seed, RunSeed(5, r.index / 2));  // the log's, as montecarlo seeds run i
    EXPECT_EQ(r.status, "converged");
    EXPECT_GE(std::stod(r.fields[gap]), 0.0);
  }
  for (int log = 0; log < 3; ++log) {
    const ExperimentRow& a = t.rows[2 * log];
    const ExperimentRow& b = t.rows[2 * log + 1];
    // One of the two is the best (gap 0); both reach the same minimum, so the
    // errors against the truth agree far inside their spread over runs.
    EXPECT_EQ(std::min(std::stod(a.fields[gap]), std::stod(b.fields[gap])), 0.0);
    EXPECT_NEAR(
        std::stod(a.fields[rms]), std::stod(b.fields[rms]), 1e-3 * std::stod(a.fields[rms]));
  }
  const std::string md = testing::ReadFile(one.markdown_path);
  EXPECT_NE(md.find("| gauss_newton | 3 | 3 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| lbfgs | 3 | 3 |"), std::string::npos) << md;
  const std::string rows = WithoutTimes(testing::ReadFile(one.csv_path));
  EXPECT_EQ(WithoutTimes(testing::ReadFile(Run(path, 2, {}, "c2").csv_path)), rows);
  MergeRequest merge;
  for (int i = 1; i <= 2; ++i)
    merge.inputs.push_back(Run(path, 2, {i, 2}, "cs" + std::to_string(i)).csv_path);
  merge.output_prefix = dir_ + "/cmerged";
  EXPECT_EQ(WithoutTimes(testing::ReadFile(MergeCommand(merge, nullptr).csv_path)), rows);
}

}  // namespace
}  // namespace pemcal
