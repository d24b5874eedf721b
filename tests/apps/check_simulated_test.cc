// `pemcal check` on simulated logs of one sensor (apps/pemcal/check.h):
// the false-alarm rate of the Wald test over independent pairs of logs with
// the same truth, and its power against a shift of the accelerometer bias by
// 2 standard errors. Each pair: log A (seed 2k) calibrated, its result
// checked on log B (seed 2k+1), and on log B' (same seed, the accelerometer
// bias shifted). The figures are printed (docs/check.md quotes them):
//   build/tests/apps/check_simulated_test
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "apps/pemcal/check.h"
#include "apps/pemcal/commands.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

constexpr int kPairs = 200;

// A short protocol (the poster's: 16 s at 100 Hz, rests between three full
// turns) with MEMS-like noise; D, b_a and b_g free (overall test: D and b_a,
// 12 degrees of freedom).
std::string Config(const std::string& data, const Eigen::Vector3d& bias) {
  char b[160];
  std::snprintf(b, sizeof b, "[%.17g, %.17g, %.17g]", bias[0], bias[1], bias[2]);
  return "data: {path: " + data +
         "}\n"
         "model:\n"
         "  name: accgyro\n"
         "  free: [accelerometer.gain_misalignment, accelerometer.bias, gyroscope.bias]\n"
         "simulation:\n"
         "  sample_rate_hz: 100\n"
         "  initial_orientation_deg: [20, -30, 0]\n"
         "  noise: {accelerometer_sigma: 0.05, gyroscope_sigma: 0.005}\n"
         "  truth: {accelerometer: {gain_misalignment: [[1.02, 0.01, -0.02], [0.005, 0.98, 0.01],"
         " [-0.01, 0.02, 1.01]], bias: " +
         std::string(b) +
         "},\n"
         "          gyroscope: {bias: [0.01, -0.02, 0.015]}}\n"
         "optimizer: {name: gauss_newton}\n"
         "output: {path: old.yaml}\n";
}

const Eigen::Vector3d kBias(0.1, -0.2, 0.15);

// P(X <= k) for X ~ Binomial(n, p).
double BinomialCdf(int k, int n, double p) {
  double sum = 0.0;
  for (int i = 0; i <= k; ++i) {
    sum += std::exp(std::lgamma(n + 1.0) - std::lgamma(i + 1.0) - std::lgamma(n - i + 1.0) +
                    i * std::log(p) + (n - i) * std::log1p(-p));
  }
  return sum;
}

// The two-sided band [lo, hi] of the count of false alarms in n pairs at
// rate p: P(X < lo) <= 0.0005 and P(X > hi) <= 0.0005 (99.9 % coverage, so
// a correct test fails it once in a thousand runs of the suite; the seeds
// are fixed, so a run either passes or fails for good).
std::pair<int, int> Band(int n, double p) {
  int lo = 0, hi = n;
  while (lo < n && BinomialCdf(lo, n, p) <= 0.0005) ++lo;            // then P(X < lo) <= 0.0005
  while (hi > 0 && 1.0 - BinomialCdf(hi - 1, n, p) <= 0.0005) --hi;  // then P(X > hi) <= 0.0005
  return {lo, hi};
}

class CheckSimulated : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::MakeTempDir("check_simulated");
    ASSERT_FALSE(dir_.empty());
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::string Simulate(const Eigen::Vector3d& bias, std::uint64_t seed, const std::string& name) {
    const std::string config = dir_ + "/sim_" + name + ".yaml";
    std::ofstream(config) << Config(name + ".csv", bias);
    SimulateRequest sim;
    sim.config_path = config;
    sim.output_path = dir_ + "/" + name + ".csv";
    sim.seed = seed;
    SimulateCommand(sim, nullptr);
    return sim.output_path;
  }
  // Calibrates a log; returns the outcome (the result is at dir/old.yaml).
  CalibrationOutcome Calibrate(const std::string& log) {
    CalibrateRequest request;
    request.config_path = dir_ + "/calibrate.yaml";
    std::ofstream(request.config_path) << Config("unused.csv", kBias);
    request.data_path = log;
    request.output_path = dir_ + "/old.yaml";
    request.threads = 1;
    return pemcal::Calibrate(request, nullptr);
  }
  CheckOutcome Check(const std::string& log, double level) {
    CheckRequest request;
    request.result_path = dir_ + "/old.yaml";
    request.data_path = log;
    request.level = level;
    request.threads = 1;
    return CheckCommand(request, nullptr);
  }
  std::string dir_;
};

TEST_F(CheckSimulated, FalseAlarmRateIsTheLevelAndAShiftOfTwoStandardErrorsIsSeen) {
  // The shift: 2 standard errors of one calibration per entry of b_a, from
  // a pilot log (seed 1000; the standard errors vary little between seeds).
  const CalibrationOutcome pilot = Calibrate(Simulate(kBias, 1000, "pilot"));
  ASSERT_TRUE(pilot.fisher_invertible);
  const std::vector<std::string> names = pilot.problem->layout().FreeEntryNames();
  Eigen::Vector3d se;
  for (int j = 0; j < 3; ++j) {
    const auto it =
        std::find(names.begin(), names.end(), "accelerometer.bias[" + std::to_string(j) + "]");
    ASSERT_NE(it, names.end());
    const int e = static_cast<int>(it - names.begin());
    se[j] = std::sqrt(pilot.covariance(e, e));
  }
  const Eigen::Vector3d shifted = kBias + 2.0 * se;

  int alarms_05 = 0, alarms_001 = 0, alarms_one_cov = 0, detected = 0, detected_block = 0;
  for (int k = 0; k < kPairs; ++k) {
    const CalibrationOutcome a = Calibrate(Simulate(kBias, 2 * k, "a"));
    ASSERT_TRUE(a.fisher_invertible) << "pair " << k;
    const CheckOutcome same = Check(Simulate(kBias, 2 * k + 1, "b"), 0.05);
    alarms_05 += !same.valid;
    alarms_001 += same.p_value < 0.001;
    // The statistic with the new fit's covariance only (the old estimate
    // taken as exact): what the test would be without C_old.
    alarms_one_cov += !CompareEstimates(a.problem->layout(),
                                        same.x_old,
                                        same.fisher_old,
                                        same.x_new,
                                        same.fisher_new,
                                        0.05,
                                        false,
                                        true)
                           .valid;
    const CheckOutcome moved = Check(Simulate(shifted, 2 * k + 1, "b_shifted"), 0.05);
    detected += !moved.valid;
    for (const BlockCheck& c : moved.blocks) {
      if (c.name == "accelerometer.bias") detected_block += c.moved;
    }
  }
  const auto [lo05, hi05] = Band(kPairs, 0.05);
  const auto [lo001, hi001] = Band(kPairs, 0.001);
  std::printf("check on simulated logs, %d pairs (99.9 %% binomial bands):\n", kPairs);
  std::printf("  false alarms at level 0.05: %d (%.3f), band [%d, %d]\n",
              alarms_05,
              alarms_05 / double(kPairs),
              lo05,
              hi05);
  std::printf("  false alarms at level 0.001: %d (%.4f), band [%d, %d]\n",
              alarms_001,
              alarms_001 / double(kPairs),
              lo001,
              hi001);
  std::printf("  false alarms at 0.05 with C_new only (no C_old): %d (%.3f)\n",
              alarms_one_cov,
              alarms_one_cov / double(kPairs));
  std::printf(
      "  power at 0.05, b_a shifted by 2 se per entry (%.3g, %.3g, %.3g m/s^2): overall "
      "%d (%.3f), the block's own test %d (%.3f)\n",
      2 * se[0],
      2 * se[1],
      2 * se[2],
      detected,
      detected / double(kPairs),
      detected_block,
      detected_block / double(kPairs));
  EXPECT_GE(alarms_05, lo05);
  EXPECT_LE(alarms_05, hi05);
  EXPECT_LE(alarms_001, hi001);
  // The sum of both covariances is what keeps the rate at the level: the
  // new one alone roughly doubles W, and the rate leaves its band.
  EXPECT_GT(alarms_one_cov, hi05);
  // Power: above the upper end of the false-alarm band, i.e. more
  // detections than a test without power gives in 99.95 % of runs.
  EXPECT_GT(detected, hi05);
  EXPECT_GT(detected_block, hi05);
}

}  // namespace
}  // namespace pemcal
