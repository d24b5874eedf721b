// The battery every model plugin passes, through the interfaces the
// command line uses (registry, experiment YAML, Simulator, Calibrate):
//   1. the gradient of its objective against central differences;
//   2. exact recovery of the truth from a noise-free simulated log;
//   3. the Monte Carlo spread of its estimates against the Cramer-Rao
//      bound (inverse Fisher information) over fixed seeds;
//   4. clear errors on bad configurations (the key named, exit status 2).
// A plugin's test fills a ConformanceCase and calls the four checks; the
// checks are gtest assertions.
#ifndef PEMCAL_TESTS_CONFORMANCE_CONFORMANCE_H_
#define PEMCAL_TESTS_CONFORMANCE_CONFORMANCE_H_

#include <string>
#include <vector>

namespace pemcal {
namespace testing {

struct BadConfig {
  std::string experiment_yaml;  ///< a whole experiment (without data/output)
  std::string expected;         ///< a part of the error message (the key, what was expected)
};

struct ConformanceCase {
  std::string name;  ///< for temporary folders and messages
  /// The `model`, `simulation` and `optimizer` sections of an experiment
  /// (data.path and output.path are added by the battery). `noise_free`
  /// is the same experiment with every sensor noise 0.
  std::string experiment_yaml, noise_free_yaml;
  /// Parameter blocks compared with the simulated truth (their Report()
  /// values are the block's own entries; every one of them free).
  std::vector<std::string> compared_blocks;
  /// Largest |estimate - truth| on the noise-free log, each entry over
  /// max(1, the largest |truth| of its block) (a matrix of 27 uT is held
  /// to 27e-8 uT at 1e-8).
  double noise_free_tolerance = 1e-6;
  /// Monte Carlo runs (seeds 1..runs) for check 3. At 200 the pooled
  /// NEES of 12-25 entries has 2400-5000 degrees of freedom: its chi-square
  /// 0.999 interval is [0.913, 1.092] at 2400, and a standard error off by
  /// 1.2x (NEES times 1.44 or 0.69) lies far outside. (At 100 runs the
  /// magnetometer's D_a(0,0) came out 4.2 standard errors off 0, a
  /// fluctuation of seeds 1-100: 1.6 at 200.)
  int monte_carlo_runs = 200;
  std::vector<BadConfig> bad_configs;
};

/// 1. At the start of a calibration of seed 1 moved by `offset` in every
/// free entry: each entry of the autodiff gradient within 1e-6 max(1, |g|)
/// of central differences (h = 1e-5).
void ExpectGradientMatchesCentralDifferences(const ConformanceCase& c, double offset);
/// 2. The noise-free log of seed 1 calibrates (converged) to the truth.
void ExpectNoiseFreeRecovery(const ConformanceCase& c);
/// The pooled slack of the accgyro and magnetometer cases: NEES / dof
/// measured 1.031-1.041 at 200 runs (sampling s.d. sqrt(2 / dof) =
/// 0.020-0.029); 1.06 is 1.5 times the largest excess of 4 %.
constexpr double kPooledSlack = 1.06;

/// 3. Over the runs: the pooled NEES, the sum over the runs of e^T P^-1 e
/// (e: the errors of the compared entries, P: their inverse Fisher) over
/// runs x entries, within the chi-square 0.999 interval of its degrees of
/// freedom times [1/pooled_slack, pooled_slack]; per compared entry, the
/// sample variance of the error within the chi-square 0.999 interval of
/// the mean predicted variance times [1/entry_slack, entry_slack], and the
/// mean error within 4 standard errors of 0. (The slacks are for what the
/// bound leaves out: the rest estimates of the nuisance parameters.)
void ExpectSpreadMatchesFisher(const ConformanceCase& c, double entry_slack, double pooled_slack);
/// 4. Every bad configuration is refused before any work with an Error
/// whose message contains `expected`, exit status 2.
void ExpectBadConfigsRefused(const ConformanceCase& c);

}  // namespace testing
}  // namespace pemcal

#endif  // PEMCAL_TESTS_CONFORMANCE_CONFORMANCE_H_
