// Coverage of the Fisher and the sandwich standard errors on hand-held logs
// with 5 % accelerometer outliers (framework/sandwich.h): how often the 95 %
// interval theta_hat +- 1.96 SE holds the simulated truth, for the entries of
// D and b_a (b_g free as well, see ModelConfigFromYaml), for the plain
// Gaussian fit and for the Student-t fit with frozen weights.
//
// Findings this test pins down (each measured at the default run count; see
// the comments at the assertions):
//   - Gaussian fit: the Fisher SEs are far too small (the model's Sigma_a,
//     from the quiet rests, knows nothing of the spikes); the sandwich SEs
//     cover, leaning wide.
//   - Student-t fit: the sandwich with the Fisher information of the frozen
//     weights as bread is too narrow, by about the factor that the weights'
//     own derivative explains. A bread that includes it (the derivative of
//     the estimating equation with the weights refrozen, by differences)
//     covers.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <ctime>
#include <memory>
#include <string>
#include <vector>

#include "apps/pemcal/commands.h"
#include "framework/error.h"
#include "framework/sandwich.h"
#include "models/accgyro/accgyro_filter.h"
#include "models/accgyro/accgyro_simulator.h"
#include "optimizers/frozen_weights.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

using accgyro::SimulationOptions;

// The hand-held protocol of the test utilities without a lever arm, with a
// share of the accelerometer samples hit by a spike of 100 sigma, at
// kRateHz.
constexpr double kRateHz = 50.0;
SimulationOptions HandHeld(double outlier_fraction) {
  SimulationOptions sim = testing::HandHeldSimulation(0.0, outlier_fraction);
  sim.sample_rate_hz = kRateHz;
  return sim;
}

std::unique_ptr<Optimizer> GaussNewton() {
  const ConfigNode cfg = ConfigNode::LoadString("optimizer: {name: gauss_newton}\n", "test.yaml");
  auto optimizer = Optimizers().Create("gauss_newton", cfg.Section("optimizer"));
  cfg.Finish();
  return optimizer;
}

// The gyroscope bias is free as well. Fixed at its rest estimate it would
// carry an error that no standard error of D and b_a includes: the spikes
// hide most of each rest from the detector (a 0.5 s window is spike-free
// with probability 0.95^50 = 8 %), so b_g comes from a few hundred samples,
// and its error turns the attitude, which leaks into the rotation part of D
// (measured: the errors of D's off-diagonal entries then exceed even the
// corrected sandwich SEs by 1.3-1.6x). Free, its uncertainty is part of the
// joint covariance whose D and b_a entries are checked.
std::unique_ptr<ModelConfig> ModelConfigFromYaml(const std::string& robust_loss) {
  const ConfigNode cfg = ConfigNode::LoadString(
      "model: {name: accgyro, free: [accelerometer.gain_misalignment, accelerometer.bias, "
      "gyroscope.bias], robust: {loss: " +
          robust_loss + "}}\n",
      "test.yaml");
  const ConfigNode model = cfg.Section("model");
  model.GetString("name", "");
  auto config = Models().Create("accgyro")->ParseCalibration(model);
  cfg.Finish();
  return config;
}

// The bread with the weights' derivative is the library's
// (optimizers/frozen_weights.h, RefrozenGradientJacobian).
Eigen::MatrixXd FrozenWeightsBread(CalibrationProblem& problem,
                                   const Objective& objective,
                                   const Eigen::VectorXd& x) {
  Eigen::MatrixXd A;
  EXPECT_TRUE(RefrozenGradientJacobian(problem, objective, x, &A));
  return A;
}

// Standard errors of one fit, D and b_a entries only (the first 12 free
// entries, row-major D then b_a), and their errors against the truth.
struct Fit {
  bool converged = false;
  Eigen::VectorXd error;
  Eigen::VectorXd se_fisher, se_sandwich;
  Eigen::VectorXd se_weights_bread;  ///< sandwich with FrozenWeightsBread (robust fits)
};
constexpr int kChecked = 12;

Fit Calibrate(const std::shared_ptr<const Sequence>& log,
              const accgyro::SimulatedTruth& truth,
              const ModelConfig& config,
              const Optimizer& optimizer,
              bool robust) {
  std::unique_ptr<CalibrationProblem> problem =
      Models().Create("accgyro")->CreateProblem(config, log);
  const ParameterLayout& layout = problem->layout();
  const std::unique_ptr<Objective> objective = problem->MakeObjective(DerivativeMethod::kAutoDiff);
  Eigen::VectorXd x = layout.FreeValues();
  const FrozenWeightsSummary s =
      MinimizeWithFrozenWeights(*problem, optimizer, *objective, &x, nullptr);
  EXPECT_EQ(problem->MaxOuterIterations() > 0, robust);
  Fit fit;
  fit.converged = s.summary.IsConverged();
  if (!fit.converged) {
    std::printf("not converged: %s\n", s.summary.BriefReport().c_str());
    return fit;
  }

  Eigen::VectorXd theta_true = layout.values();
  const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> D = truth.gain;
  theta_true.segment<9>(accgyro::kGainOffset) =
      Eigen::Map<const Eigen::Matrix<double, 9, 1>>(D.data());
  theta_true.segment<3>(accgyro::kAccBiasOffset) = truth.acc_bias;
  theta_true.segment<3>(accgyro::kGyroBiasOffset) = truth.gyro_bias;
  fit.error = (x - layout.FreeValues(theta_true)).head(kChecked);

  double V;
  Eigen::VectorXd g;
  Eigen::MatrixXd I, J;
  EXPECT_TRUE(objective->Evaluate(x, &V, &g, &I));
  EXPECT_TRUE(objective->ScoreOuterProduct(x, &J));
  const Eigen::MatrixXd fisher_cov = SandwichCovariance(I, I);  // = I^-1
  fit.se_fisher = fisher_cov.diagonal().head(kChecked).cwiseSqrt();
  fit.se_sandwich = SandwichCovariance(I, J).diagonal().head(kChecked).cwiseSqrt();
  if (robust) {
    const Eigen::MatrixXd A = FrozenWeightsBread(*problem, *objective, x);
    fit.se_weights_bread = GeneralSandwich(A, J).diagonal().head(kChecked).cwiseSqrt();
  }
  return fit;
}

// Coverage of the interval +- 1.96 se, and the mean of (error / se)^2, over
// every run and checked entry.
struct Coverage {
  int covered = 0, entries = 0;
  double sum_z2 = 0.0;
  void Add(const Eigen::VectorXd& error, const Eigen::VectorXd& se) {
    for (int i = 0; i < error.size(); ++i) {
      covered += std::abs(error[i]) <= 1.96 * se[i];
      sum_z2 += (error[i] / se[i]) * (error[i] / se[i]);
      ++entries;
    }
  }
  double rate() const { return static_cast<double>(covered) / entries; }
  double mean_z2() const { return sum_z2 / entries; }
};

// Runs: at 50 Hz (2430 samples) one costs about 0.31 s of CPU in a Release
// build, most of it the Student-t fit's bread (30 refreezes to a fixed point
// and gradients). 400 runs give the coverage band of +-0.033 below. A run
// whose log has no rest for the detector, or one of whose two fits does not
// converge, is skipped and replaced by the next seed; at most 3 may be.
constexpr int kRuns = 400;
constexpr int kMaxSkipped = 3;

// The coverages of the runs, with what the test prints.
struct Study {
  Coverage g_fisher, g_sandwich, t_fisher, t_sandwich, t_weights;
  // Student-t: frozen-bread over weights-bread sandwich SE, mean over the
  // entries of a run; its sum and range over the runs.
  double se_ratio_sum = 0.0, se_ratio_min = 1e9, se_ratio_max = 0.0;
  int runs = 0, skipped = 0;
  std::vector<double> run_coverage;  ///< per run, of the reported Student-t sandwich
};

// kRuns logs from seed 5000 on, skipping those that cannot be calibrated or
// whose fits do not converge (until more than kMaxSkipped are).
Study RunStudy() {
  const auto optimizer = GaussNewton();
  const auto gaussian = ModelConfigFromYaml("gaussian");
  const auto student_t = ModelConfigFromYaml("student_t");
  Study st;
  for (std::uint64_t seed = 5000; st.runs < kRuns && st.skipped <= kMaxSkipped; ++seed) {
    accgyro::SimulatedTruth truth;
    auto log = std::make_shared<const Sequence>(accgyro::Simulate(HandHeld(0.05), seed, &truth));
    Fit g, t;
    try {
      g = Calibrate(log, truth, *gaussian, *optimizer, false);
    } catch (const Error& e) {
      // The spikes can leave no window quiet enough for the rest detector:
      // such a log cannot be calibrated at all.
      std::printf("seed %d skipped: %s\n", static_cast<int>(seed), e.what());
      ++st.skipped;
      continue;
    }
    if (g.converged) t = Calibrate(log, truth, *student_t, *optimizer, true);
    if (!g.converged || !t.converged) {
      std::printf("seed %d skipped: a fit did not converge\n", static_cast<int>(seed));
      ++st.skipped;
      continue;
    }
    st.g_fisher.Add(g.error, g.se_fisher);
    st.g_sandwich.Add(g.error, g.se_sandwich);
    st.t_fisher.Add(t.error, t.se_fisher);
    st.t_sandwich.Add(t.error, t.se_sandwich);
    st.t_weights.Add(t.error, t.se_weights_bread);
    Coverage one;
    one.Add(t.error, t.se_weights_bread);
    st.run_coverage.push_back(one.rate());
    const double ratio = (t.se_sandwich.array() / t.se_weights_bread.array()).mean();
    st.se_ratio_sum += ratio;
    st.se_ratio_min = std::min(st.se_ratio_min, ratio);
    st.se_ratio_max = std::max(st.se_ratio_max, ratio);
    ++st.runs;
  }
  return st;
}

TEST(SandwichMonteCarlo, SandwichCoversOnOutlierLogsWhereFisherDoesNot) {
  const std::clock_t start = std::clock();
  const Study st = RunStudy();
  const int runs = st.runs, skipped = st.skipped;
  EXPECT_LE(skipped, kMaxSkipped);
  ASSERT_EQ(runs, kRuns) << skipped << " logs skipped";
  const Coverage &g_fisher = st.g_fisher, &g_sandwich = st.g_sandwich, &t_fisher = st.t_fisher,
                 &t_sandwich = st.t_sandwich, &t_weights = st.t_weights;
  const double cpu = static_cast<double>(std::clock() - start) / CLOCKS_PER_SEC;
  const double se_ratio = st.se_ratio_sum / runs;
  double mean_run = 0.0, var_run = 0.0;
  for (double c : st.run_coverage) mean_run += c / runs;
  for (double c : st.run_coverage) var_run += (c - mean_run) * (c - mean_run) / (runs - 1);
  std::printf(
      "s.d. over the runs of a run's coverage (student_t, the weights' derivative): "
      "%.3f (12 independent entries would give %.3f, one entry %.3f)\n",
      std::sqrt(var_run),
      std::sqrt(0.95 * 0.05 / 12),
      std::sqrt(0.95 * 0.05));
  std::printf("%d runs (%d logs skipped), 5 %% outliers, D and b_a entries, %.1f s CPU\n",
              runs,
              skipped,
              cpu);
  std::printf("coverage of +-1.96 SE (mean (error/SE)^2):\n");
  std::printf("  gaussian   fisher %.3f (%.2f)  sandwich %.3f (%.2f)\n",
              g_fisher.rate(),
              g_fisher.mean_z2(),
              g_sandwich.rate(),
              g_sandwich.mean_z2());
  std::printf(
      "  student_t  fisher %.3f (%.2f)  sandwich %.3f (%.2f)  sandwich with the "
      "weights' derivative %.3f (%.2f)\n",
      t_fisher.rate(),
      t_fisher.mean_z2(),
      t_sandwich.rate(),
      t_sandwich.mean_z2(),
      t_weights.rate(),
      t_weights.mean_z2());
  std::printf("  student_t  frozen-bread / weights-bread sandwich SE: %.3f (runs: %.3f-%.3f)\n",
              se_ratio,
              st.se_ratio_min,
              st.se_ratio_max);

  // The tolerance on a coverage: the 12 entries of one run share the log and
  // could be correlated, so the count is treated as if each run gave one
  // Bernoulli(0.95) outcome: s.d. sqrt(0.95 0.05 / runs) = 0.0109 at 400
  // runs, and three of them give the band 0.95 +- 0.033, [0.917, 0.983].
  // (Conservative: the measured s.d. of a run's coverage, 0.079, is near the
  // 0.063 of 12 independent entries, so the coverage's own s.d. is about
  // 0.004.) The mean of z^2 = (error / SE)^2, 1 for a right SE, has variance
  // 2; with the same count its s.d. is sqrt(2 / runs) = 0.071 and three of
  // them allow [0.79, 1.21]: an SE too wide by 1.13x or too narrow by 1.1x
  // fails.
  const double p = 0.95;
  const double sd = std::sqrt(p * (1.0 - p) / runs), z2_sd = std::sqrt(2.0 / runs);
  auto expect_coverage = [&](const Coverage& c, const char* what) {
    EXPECT_GT(c.rate(), p - 3.0 * sd) << what;
    EXPECT_LT(c.rate(), p + 3.0 * sd) << what;
  };
  // Gaussian fit: the sandwich covers (measured: 0.975) but leans wide, mean
  // z^2 0.69, outside the band for a right SE. It does because the spikes
  // also pull the filter's state, and the innovations after a spike partly
  // undo it: the scores of this misstated filter are negatively correlated
  // over a few dozen samples, which sum_t s_t s_t^T does not see (a 100-lag
  // Newey-West meat gave 0.94 in an experiment; the white-score meat is exact
  // for a correctly specified filter). Its mean z^2 is held to the measured
  // 0.69 +- 3 s.d. (z^2 of variance 2 x 0.69^2: 0.049 at 400 runs).
  expect_coverage(g_sandwich, "gaussian, sandwich");
  EXPECT_GT(g_sandwich.mean_z2(), 0.54);
  EXPECT_LT(g_sandwich.mean_z2(), 0.84);
  // Gaussian fit, Fisher: the likelihood believes Sigma_a from the quiet
  // rests, so SEs are an order of magnitude too small (measured: 0.096, mean
  // z^2 335).
  EXPECT_LT(g_fisher.rate(), p - 3.0 * sd);
  EXPECT_GT(g_fisher.mean_z2(), 1.0 + 3.0 * z2_sd);
  // Student-t, the weights' derivative in the bread: covers (measured 0.938, mean z^2 1.09).
  expect_coverage(t_weights, "student_t, sandwich with the weights' derivative");
  EXPECT_GT(t_weights.mean_z2(), 1.0 - 3.0 * z2_sd);
  EXPECT_LT(t_weights.mean_z2(), 1.0 + 3.0 * z2_sd);
  // The frozen-weights Fisher information as bread leaves out dw/dx and is
  // too large: the weights fall as an innovation grows, so the estimating
  // equation changes more slowly with x than at frozen weights. (The Fisher
  // information itself is right for what it is: central differences of the
  // gradient at frozen weights matched it to 0.1 % in an experiment.) For a
  // location in clean Gaussian 3-vectors with nu = 4 the ratio of the two
  // breads is E[w + e_1 dw/de_1] / E[w] = 0.79 (w = 7 / (4 + d2), d2 ~
  // chi2(3)), and the sandwich SEs shrink by that factor; in the filter,
  // where the frozen weights scale R but not the state's part of S, the
  // measured ratio is 0.846 (0.832-0.858 over the runs). The coverage
  // then falls to 0.887 (measured, mean z^2 1.52), below the band.
  EXPECT_LT(t_sandwich.rate(), p - 3.0 * sd);
  EXPECT_GT(t_sandwich.mean_z2(), 1.0 + 3.0 * z2_sd);
  EXPECT_LT(se_ratio, 0.9);
  EXPECT_GT(se_ratio, 0.7);
}

}  // namespace
}  // namespace pemcal
