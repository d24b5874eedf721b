// Estimation on simulated logs: exact recovery without noise (T7) and a
// fixed-seed Monte Carlo against the Fisher bound (T9).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "optimizers/gauss_newton.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

TEST(AccGyroRecovery, NoiseFreeLogIsRecoveredExactlyFromIdentity) {
  accgyro::SimulationOptions sim = testing::PosterSimulation();
  sim.acc_sigma = 0.0;
  sim.gyro_sigma = 0.0;
  // The z turn from level carries no information; start tilted so that all
  // three turns excite the accelerometer.
  sim.initial_rpy_deg = Eigen::Vector3d(20, -30, 0);
  const auto p = testing::MakeSimulatedProblem(sim, 1, /*known_nuisance=*/true);
  const auto objective = testing::AutoDiff(p);
  Eigen::VectorXd x = p.setup.layout.FreeValues();  // D = I, b_a = 0
  const Eigen::Matrix3d identity = Eigen::Matrix3d::Identity();
  ASSERT_EQ(x.head(9), Eigen::Map<const Eigen::VectorXd>(identity.data(), 9));
  // docs/results.md's claim ("Accuracy on simulated logs"): converged from
  // the identity in fewer than 15
  // iterations (the default budget is larger, so the bound can fail).
  const Summary s = GaussNewtonOptimizer().Minimize(*objective, &x);
  ASSERT_EQ(s.termination, TerminationType::kConverged) << s.BriefReport();
  EXPECT_LT(s.iterations, 15) << s.BriefReport();
  const Eigen::VectorXd truth = p.setup.layout.FreeValues(p.theta_true);
  EXPECT_LT((x - truth).cwiseAbs().maxCoeff(), 1e-8) << (x - truth).transpose();
  double previous = s.initial_cost;
  for (const auto& r : s.records) {
    EXPECT_LE(r.cost, previous) << "iteration " << r.iteration;
    previous = r.cost;
  }
  // Calibrated samples at rest have norm g.
  const Eigen::Matrix3d D = accgyro::GainOf(p.setup.layout.Expand(x));
  const Eigen::Vector3d b = x.segment<3>(9);
  for (int k = 0; k < 100; ++k) {
    EXPECT_NEAR((D.inverse() * (p.log->acc[k] - b)).norm(), sim.gravity, 1e-9 * sim.gravity);
  }
}

struct MonteCarloResult {
  Eigen::VectorXd mean_error, sd;  // over runs, per free parameter
  Eigen::MatrixXd mean_fisher;     // Fisher at the truth, averaged over runs
  double rmse_gain = 0.0, rmse_bias = 0.0;
};

MonteCarloResult RunMonteCarlo(int runs,
                               bool known_nuisance,
                               const accgyro::AccGyroConfig& config = {}) {
  const accgyro::SimulationOptions sim = testing::PosterSimulation();
  Eigen::MatrixXd errors(runs, 12);
  Eigen::MatrixXd fisher_sum = Eigen::MatrixXd::Zero(12, 12);
  for (int m = 0; m < runs; ++m) {
    const auto p = testing::MakeSimulatedProblem(sim, 1000 + m, known_nuisance, config);
    const auto objective = testing::AutoDiff(p);
    Eigen::VectorXd x = p.setup.layout.FreeValues();
    const Summary s = GaussNewtonOptimizer().Minimize(*objective, &x);
    EXPECT_EQ(s.termination, TerminationType::kConverged) << "run " << m << ": " << s.BriefReport();
    const Eigen::VectorXd truth = p.setup.layout.FreeValues(p.theta_true);
    errors.row(m) = (x - truth).transpose();
    // The bound uses the truth with the nuisance parameters known.
    const auto known = testing::MakeSimulatedProblem(sim, 1000 + m, true);
    double V;
    Eigen::VectorXd g;
    Eigen::MatrixXd F;
    EXPECT_TRUE(testing::AutoDiff(known)->Evaluate(truth, &V, &g, &F));
    fisher_sum += F;
  }
  MonteCarloResult r;
  r.mean_error = errors.colwise().mean().transpose();
  r.sd =
      ((errors.rowwise() - r.mean_error.transpose()).array().square().colwise().sum() / (runs - 1))
          .sqrt()
          .transpose();
  r.mean_fisher = fisher_sum / runs;
  r.rmse_gain = std::sqrt(errors.leftCols(9).array().square().mean());
  r.rmse_bias = std::sqrt(errors.rightCols(3).array().square().mean());
  return r;
}

// M = 100 runs: the sampling s.d. of an s.d. ratio is 1/sqrt(2(M-1)) = 7 %,
// so the pooled ratios (9 and 3 parameters) have about 2.4 % and 4 %, and a
// single parameter's about 7 %: [0.75, 1.33] is more than 3.5 sampling s.d.
// from 1 for every pooled figure and for each parameter.
TEST(AccGyroMonteCarlo, SpreadMatchesTheFisherBoundWithKnownNuisance) {
  const int runs = 100;
  const MonteCarloResult mc = RunMonteCarlo(runs, true);
  const Eigen::MatrixXd crlb = mc.mean_fisher.inverse();
  const Eigen::VectorXd bound = crlb.diagonal().cwiseSqrt();
  for (int i = 0; i < 12; ++i) {
    const double ratio = mc.sd[i] / bound[i];
    EXPECT_GT(ratio, 0.75) << "parameter " << i;
    EXPECT_LT(ratio, 1.33) << "parameter " << i;
    // |mean error| within 4 sampling s.d. of the mean (sd / sqrt(M)).
    EXPECT_LT(std::abs(mc.mean_error[i]), 4.0 * mc.sd[i] / std::sqrt(runs)) << "parameter " << i;
  }
  const double bound_gain = std::sqrt(crlb.diagonal().head(9).mean());
  const double bound_bias = std::sqrt(crlb.diagonal().tail(3).mean());
  EXPECT_GT(mc.rmse_gain / bound_gain, 0.75);
  EXPECT_LT(mc.rmse_gain / bound_gain, 1.33);
  EXPECT_GT(mc.rmse_bias / bound_bias, 0.75);
  EXPECT_LT(mc.rmse_bias / bound_bias, 1.33);
  std::printf(
      "known nuisance, %d runs: RMSE D %.5f (bound %.5f, ratio %.3f), b_a %.5f m/s^2 "
      "(bound %.5f, ratio %.3f)\n",
      runs,
      mc.rmse_gain,
      bound_gain,
      mc.rmse_gain / bound_gain,
      mc.rmse_bias,
      bound_bias,
      mc.rmse_bias / bound_bias);
}

// The poster's two-stage procedure (b_g, Sigma_a, Sigma_g and the tilt from
// rest periods) costs accuracy; docs/theory.md sections 3.3 and 5.3 put it at up
// to about 1.5x the bound with the nuisance parameters known. Pooling the
// nuisance estimates over every rest keeps it there; the first rest alone
// (the poster's literal procedure) is worse, and is reported for reference.
TEST(AccGyroMonteCarlo, TwoStageProcedureStaysWithinOneAndAHalfTimesTheBound) {
  const int runs = 60;
  const MonteCarloResult pooled = RunMonteCarlo(runs, false);
  accgyro::AccGyroConfig first_rest_only;
  first_rest_only.pool_rests = false;
  const MonteCarloResult first = RunMonteCarlo(runs, false, first_rest_only);
  const Eigen::MatrixXd crlb = pooled.mean_fisher.inverse();
  const double bound_gain = std::sqrt(crlb.diagonal().head(9).mean());
  const double bound_bias = std::sqrt(crlb.diagonal().tail(3).mean());
  // Two-sided: no estimator beats the bound beyond sampling error. With M =
  // 60 an s.d. ratio has a sampling s.d. of 1/sqrt(2 (M-1)) = 9 % for one
  // parameter, less pooled; 0.68 is 3.5 of those below 1.
  EXPECT_GT(pooled.rmse_gain / bound_gain, 0.68);
  EXPECT_LT(pooled.rmse_gain / bound_gain, 1.5);
  EXPECT_GT(pooled.rmse_bias / bound_bias, 0.68);
  EXPECT_LT(pooled.rmse_bias / bound_bias, 1.5);
  EXPECT_LT(pooled.rmse_gain, first.rmse_gain);
  for (const auto* r : {&pooled, &first}) {
    std::printf(
        "estimated nuisance (%s), %d runs: RMSE D %.5f (bound %.5f, ratio %.3f), "
        "b_a %.5f m/s^2 (bound %.5f, ratio %.3f)\n",
        r == &pooled ? "all rests" : "first rest",
        runs,
        r->rmse_gain,
        bound_gain,
        r->rmse_gain / bound_gain,
        r->rmse_bias,
        bound_bias,
        r->rmse_bias / bound_bias);
  }
}

}  // namespace
}  // namespace pemcal
