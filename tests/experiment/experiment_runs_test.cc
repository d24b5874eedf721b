// `pemcal experiment` (kind montecarlo) run in-process: the table does not
// depend on the thread count or the sharding, a failed run is a row, and the
// Monte Carlo spread agrees with the Fisher bound.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include "apps/pemcal/experiment.h"
#include "framework/error.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

constexpr const char* kRandomTruth =
    "{gain_sigma: 0.01, acc_bias_sigma: 0.1, gyro_bias_sigma: 0.01, acc_noise_log_sigma: 0.2, "
    "gyro_noise_log_sigma: 0.2}";

class ExperimentRunsTest : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = testing::MakeTempDir("experiment_runs"); }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  // A short protocol (1.5 s rest, 3 s turns about x, y, z, 1 s rests: 12.5 s
  // at 100 Hz) with a random D, b_a, b_g and noise s.d. per run.
  std::string Config(int runs,
                     const std::string& free,
                     const std::string& optimizer_extra = "",
                     const std::string& random_truth = kRandomTruth) {
    const std::string path = dir_ + "/mc.yaml";
    std::ofstream(path)
        << "model:\n  name: accgyro\n  free: [" << free << "]\n"
        << "optimizer:\n  name: gauss_newton\n"
        << optimizer_extra
        << "simulation:\n  profile:\n    - {rest: 1.5}\n"
           "    - {turn: x, angle_deg: 360, duration: 3.0}\n    - {rest: 1.0}\n"
           "    - {turn: y, angle_deg: 360, duration: 3.0}\n    - {rest: 1.0}\n"
           "    - {turn: z, angle_deg: 360, duration: 3.0}\n    - {rest: 1.0}\n"
           "  noise: {accelerometer_sigma: 0.1, gyroscope_sigma: 0.02}\n"
           "  random_truth: "
        << random_truth << "\n"
        << "experiment:\n  kind: montecarlo\n  runs: " << runs
        << "\n  seed: 7\n"
           "  output: out/mc\n  reference: {source: a test, rmse: {accelerometer.bias: 0.05}}\n";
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
  std::string dir_;
};

// One process on 1 and 2 threads, and 2 and 4 shards merged: the same CSV
// bytes and the same PREFIX.md.
TEST_F(ExperimentRunsTest, TableIsTheSameForAnyThreadCountAndSharding) {
  const std::string config = Config(24,
                                    "accelerometer.gain_misalignment, accelerometer.bias, "
                                    "gyroscope.bias, accelerometer.noise_log_sd");
  const ExperimentOutcome one = Run(config, 1, {}, "one");
  ASSERT_EQ(one.table.rows.size(), 24u);
  const std::string csv = testing::ReadFile(one.csv_path);
  const std::string md = testing::ReadFile(one.markdown_path);
  EXPECT_EQ(testing::ReadFile(Run(config, 2, {}, "two").csv_path), csv);
  for (int n : {2, 4}) {
    MergeRequest merge;
    for (int i = 1; i <= n; ++i) {
      const std::string prefix = "shard" + std::to_string(n) + "_" + std::to_string(i);
      const ExperimentOutcome part = Run(config, 2, {i, n}, prefix);
      for (const ExperimentRow& r : part.table.rows) EXPECT_EQ(r.index % n, i - 1);
      merge.inputs.push_back(part.csv_path);
    }
    merge.output_prefix = dir_ + "/merged" + std::to_string(n);
    merge.config_path = config;  // its reference table
    const ExperimentOutcome merged = MergeCommand(merge, nullptr);
    EXPECT_EQ(testing::ReadFile(merged.csv_path), csv) << n << " shards";
    EXPECT_EQ(testing::ReadFile(merged.markdown_path), md) << n << " shards";
  }
  // Every run converged here, and the reference is printed beside ours.
  for (const ExperimentRow& r : one.table.rows) EXPECT_EQ(r.status, "converged");
  EXPECT_NE(md.find("| accelerometer.bias | 0.05 |"), std::string::npos) << md;
  EXPECT_NE(csv.find(",accelerometer.gain_misalignment[0][1],accelerometer.gain_misalignment[0][1]"
                     ".se,accelerometer.gain_misalignment[0][1].truth,"),
            std::string::npos);
}

// Run i's seed is RunSeed(experiment.seed, i) whatever the shard, distinct
// across runs; and a shard's rows are the unsharded run's rows, bit for bit.
TEST_F(ExperimentRunsTest, SeedOfARunDependsOnlyOnTheSeedAndItsIndex) {
  const std::string config = Config(9, "accelerometer.gain_misalignment, accelerometer.bias");
  const ExperimentOutcome all = Run(config, 2, {}, "all");
  const ExperimentOutcome third = Run(config, 1, {3, 3}, "third");
  ASSERT_EQ(third.table.rows.size(), 3u);
  for (const ExperimentRow& r : third.table.rows) {
    EXPECT_EQ(r.seed, RunSeed(7, r.index));
    const ExperimentRow& same = all.table.rows[r.index];
    EXPECT_EQ(same.seed, r.seed);
    EXPECT_EQ(same.fields, r.fields);
  }
  std::set<std::uint64_t> seeds;
  for (long i = 0; i < 1000; ++i) seeds.insert(RunSeed(7, i));
  EXPECT_EQ(seeds.size(), 1000u);
  EXPECT_NE(RunSeed(7, 0), RunSeed(8, 0));
}

// A fit stopped by max_iterations is a row with its status and exit status
// (4, as `pemcal calibrate`'s) and empty fields, and the experiment goes on.
TEST_F(ExperimentRunsTest, FailedRunIsARowWithEmptyFields) {
  const std::string config = Config(3,
                                    "accelerometer.gain_misalignment, accelerometer.bias",
                                    "  max_iterations: 1\n",
                                    "{gain_sigma: 0.05}");
  const ExperimentOutcome out = Run(config, 2, {}, "failed");
  ASSERT_EQ(out.table.rows.size(), 3u);
  int failed = 0;
  for (const ExperimentRow& r : out.table.rows) {
    if (r.status == "converged") continue;
    ++failed;
    EXPECT_EQ(r.status, "max_iterations");
    EXPECT_EQ(r.exit_status, 4);
    for (const std::string& f : r.fields) EXPECT_EQ(f, "");
  }
  ASSERT_GT(failed, 0) << "one Gauss-Newton step from D = I should not converge";
  const std::string csv = testing::ReadFile(out.csv_path);
  EXPECT_NE(csv.find(",max_iterations,4,,,,"), std::string::npos);
  EXPECT_NE(out.markdown.find("| " + std::to_string(failed) + " |\n"), std::string::npos)
      << out.markdown;
}

// With a fixed truth, the estimates' spread is the Fisher bound's: per block
// RMSE / bound = sqrt(mean of (err/se)^2). If each run's normalized errors
// are N(0, 1), the mean of the squares over R runs (each contributing m
// possibly correlated entries) has s.d. at most sqrt(2 / R) (the fully
// correlated case, where a run counts once), so the ratio, its square root,
// has s.d. at most sqrt(2 / R) / 2 = 1 / sqrt(2 R): 0.0645 for R = 120. The
// test allows 3 of them on both sides, [0.81, 1.19]; the asymptotic bound's
// own error on 12.5 s logs is a few percent (docs/results.md).
TEST_F(ExperimentRunsTest, MonteCarloSpreadMatchesTheFisherBound) {
  const int runs = 120;
  // Fixed truth (the simulator's default D = I, b_a = 0, b_g = 0).
  const std::string config =
      Config(runs, "accelerometer.gain_misalignment, accelerometer.bias", "", "{}");
  const ExperimentOutcome out = Run(config, 2, {}, "bound");
  const double half_band = 3.0 / std::sqrt(2.0 * runs);
  for (const BlockStatistics& s : SummarizeExperiment(out.table)) {
    EXPECT_EQ(s.runs, runs) << s.block;
    EXPECT_NEAR(s.rmse / s.bound, 1.0, half_band)
        << s.block << ": RMSE " << s.rmse << ", bound " << s.bound;
  }
}

TEST_F(ExperimentRunsTest, ConfigProblemsNameTheirKeys) {
  const std::string path = dir_ + "/bad.yaml";
  std::ofstream(path) << "model:\n  name: accgyro\n  free: auto\nsimulation: {}\n"
                         "experiment:\n  kind: fleetx\n  runs: 0\n";
  ExperimentRequest r;
  r.config_path = path;
  try {
    ExperimentCommand(r, nullptr);
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("experiment.kind"), std::string::npos) << what;
    EXPECT_NE(what.find("montecarlo"), std::string::npos) << what;
    EXPECT_NE(what.find("experiment.runs"), std::string::npos) << what;
    EXPECT_NE(what.find("experiment.output"), std::string::npos) << what;
  }
  std::ofstream(path) << "model:\n  name: accgyro\n  free: auto\nsimulation: {}\n"
                         "experiment:\n  kind: montecarlo\n  runs: 2\n  output: x\n";
  try {
    ExperimentCommand(r, nullptr);
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("model.free"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace pemcal
