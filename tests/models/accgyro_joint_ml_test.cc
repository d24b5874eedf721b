// Joint maximum likelihood of every block (docs/theory.md sections 3.3, 5.3):
// gradients of the new blocks, the gyroscope gain with its frame gauge,
// Monte Carlo against the joint Fisher bound, filter consistency at the
// truth, and determinism.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>

#include "framework/identifiability.h"
#include "optimizers/gauss_newton.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

const std::vector<std::string> kAllBlocks = {"accelerometer.gain_misalignment",
                                             "accelerometer.bias",
                                             "gyroscope.bias",
                                             "gyroscope.gain_misalignment",
                                             "accelerometer.noise_log_sd",
                                             "accelerometer.noise_cholesky_offdiag",
                                             "gyroscope.noise_log_sd",
                                             "gyroscope.noise_cholesky_offdiag",
                                             "initial_tilt"};

TEST(AccGyroJointMl, GradientOfEveryBlockMatchesCentralDifferences) {
  accgyro::AccGyroConfig config;
  config.free = kAllBlocks;
  accgyro::SimulationOptions sim = testing::PosterSimulation();
  sim.initial_rpy_deg = Eigen::Vector3d(10, -15, 30);
  const auto p = testing::MakeSimulatedProblem(sim, 17, false, config);
  const auto objective = testing::AutoDiff(p);
  ASSERT_EQ(objective->NumParameters(), 9 + 3 + 3 + 9 + 12 + 2 - 3);  // D upper triangular
  Eigen::VectorXd x = p.setup.layout.FreeValues();
  for (int i = 0; i < x.size(); ++i) x[i] += 0.005 * std::cos(2.0 + i);
  testing::ExpectGradientMatchesCentralDifferences(*objective, x, p.setup.layout.FreeEntryNames());
}

TEST(AccGyroJointMl, GyroscopeGainIsRecoveredWithTheAccelerometerFrameGauge) {
  accgyro::SimulationOptions sim = testing::PosterSimulation();
  sim.acc_sigma = 0.0;
  sim.gyro_sigma = 0.0;
  sim.initial_rpy_deg = Eigen::Vector3d(25, -35, 10);
  // The gauge: the body frame is the accelerometer's, so the true D is
  // upper triangular; G carries the gyroscope's scales and misalignment.
  sim.gain << 1.04, 0.02, -0.03, 0.0, 0.97, 0.04, 0.0, 0.0, 1.02;
  sim.gyro_gain << 1.03, -0.01, 0.02, 0.015, 0.98, -0.02, -0.01, 0.025, 1.01;
  accgyro::AccGyroConfig config;
  config.free = {
      "accelerometer.gain_misalignment", "accelerometer.bias", "gyroscope.gain_misalignment"};
  const auto p = testing::MakeSimulatedProblem(sim, 1, true, config);
  Eigen::VectorXd x = p.setup.layout.FreeValues();
  const Summary s = GaussNewtonOptimizer().Minimize(*testing::AutoDiff(p), &x);
  ASSERT_EQ(s.termination, TerminationType::kConverged) << s.BriefReport();
  Eigen::VectorXd truth = p.theta_true;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) truth[accgyro::kGyroGainOffset + 3 * r + c] = sim.gyro_gain(r, c);
  }
  const Eigen::VectorXd est = p.setup.layout.Expand(x);
  EXPECT_LT((est - truth).cwiseAbs().maxCoeff(), 1e-7) << (est - truth).transpose();
}

TEST(AccGyroJointMl, BothGainsFreeWithoutTheGaugeWouldBeSingular) {
  // The mirror check of the gauge: freeing all nine entries of D next to G
  // leaves a 3-dimensional null space, which the verdict reports.
  accgyro::AccGyroConfig config;
  config.free = {"accelerometer.gain_misalignment", "gyroscope.gain_misalignment"};
  accgyro::SimulationOptions sim = testing::PosterSimulation();
  sim.initial_rpy_deg = Eigen::Vector3d(25, -35, 10);
  auto p = testing::MakeSimulatedProblem(sim, 2, true, config);
  p.setup.layout.SetEntryMask("accelerometer.gain_misalignment", {1, 1, 1, 1, 1, 1, 1, 1, 1});
  const IdentifiabilityReport r =
      AnalyzeIdentifiability(testing::FisherAtTruth(p), p.setup.layout.FreeEntryNames());
  EXPECT_FALSE(r.identifiable);
  EXPECT_EQ(r.weak.size(), 3u);
}

TEST(AccGyroJointMl, FilterIsConsistentAtTheTruth) {
  // T10: mean NIS = 3 +- 3 sqrt(6/N), whitened innovations white at lags 1-10.
  accgyro::SimulationOptions sim = testing::PosterSimulation();
  sim.repeat = 4;  // N = 6400
  const auto p = testing::MakeSimulatedProblem(sim, 23, true);
  const auto problem_objective = testing::AutoDiff(p);
  struct Sink {
    std::vector<Eigen::Vector3d> w;
    double nis = 0;
    void operator()(int, const Innovation<double, 3>& inn) {
      nis += inn.mahalanobis2;
      w.push_back(inn.whitened);
    }
    void Auxiliary(int, const Innovation<double, 3>&) {}
  } sink;
  double V;
  ASSERT_TRUE(p.cost->Evaluate(p.theta_true.data(), &V, sink));
  const double N = static_cast<double>(sink.w.size());
  EXPECT_NEAR(sink.nis / N, 3.0, 3.0 * std::sqrt(6.0 / N));
  for (int c = 0; c < 3; ++c) {
    double var = 0;
    for (const auto& v : sink.w) var += v[c] * v[c];
    for (int lag = 1; lag <= 10; ++lag) {
      double acc = 0;
      for (std::size_t t = 0; t + lag < sink.w.size(); ++t)
        acc += sink.w[t][c] * sink.w[t + lag][c];
      EXPECT_LT(std::abs(acc / var), 3.0 / std::sqrt(N)) << "component " << c << " lag " << lag;
    }
  }
}

TEST(AccGyroJointMl, SameSeedGivesBitIdenticalEstimates) {
  accgyro::AccGyroConfig config;
  config.free = {"accelerometer.gain_misalignment", "accelerometer.bias", "gyroscope.bias"};
  Eigen::VectorXd first;
  for (int run = 0; run < 2; ++run) {
    const auto p = testing::MakeSimulatedProblem(testing::PosterSimulation(), 99, false, config);
    Eigen::VectorXd x = p.setup.layout.FreeValues();
    GaussNewtonOptimizer().Minimize(*testing::AutoDiff(p), &x);
    if (run == 0) {
      first = x;
    } else {
      ASSERT_EQ(first.size(), x.size());
      EXPECT_EQ(std::memcmp(first.data(), x.data(), sizeof(double) * x.size()), 0);
    }
  }
}

// Joint ML of D, b_a, b_g and both noise covariances against the poster's
// two-stage procedure on the same logs. M = 200: the sampling s.d. of an
// RMSE ratio is about 1/sqrt(2 M k) for k pooled entries, 1.7 % for the 9 of
// D and 2.9 % for a 3-vector, so 1.15 is more than 5 s.d. above 1 and 0.85
// more than 5 s.d. below (two-sided: an RMSE far under the bound would mean
// a wrong bound or a wrong test).
TEST(AccGyroJointMl, MonteCarloReachesTheJointFisherBound) {
  const int runs = 200;
  const accgyro::SimulationOptions sim = testing::PosterSimulation();
  accgyro::AccGyroConfig joint;
  joint.free = {"accelerometer.gain_misalignment",
                "accelerometer.bias",
                "gyroscope.bias",
                "accelerometer.noise_log_sd",
                "accelerometer.noise_cholesky_offdiag",
                "gyroscope.noise_log_sd",
                "gyroscope.noise_cholesky_offdiag"};
  const int n = 27;
  Eigen::MatrixXd errors(runs, n), two_stage(runs, 12);
  Eigen::MatrixXd fisher_sum = Eigen::MatrixXd::Zero(n, n);
  for (int m = 0; m < runs; ++m) {
    const auto p = testing::MakeSimulatedProblem(sim, 5000 + m, false, joint);
    const auto objective = testing::AutoDiff(p);
    ASSERT_EQ(objective->NumParameters(), n);
    Eigen::VectorXd x = p.setup.layout.FreeValues();
    const Summary s = GaussNewtonOptimizer().Minimize(*objective, &x);
    EXPECT_EQ(s.termination, TerminationType::kConverged) << s.BriefReport();
    const Eigen::VectorXd truth = p.setup.layout.FreeValues(p.theta_true);
    errors.row(m) = (x - truth).transpose();
    double V;
    Eigen::VectorXd g;
    Eigen::MatrixXd F;
    EXPECT_TRUE(objective->Evaluate(truth, &V, &g, &F));
    fisher_sum += F;
    // The poster's two-stage procedure on the same log.
    const auto q = testing::MakeSimulatedProblem(sim, 5000 + m, false);
    Eigen::VectorXd y = q.setup.layout.FreeValues();
    GaussNewtonOptimizer().Minimize(*testing::AutoDiff(q), &y);
    two_stage.row(m) = (y - q.setup.layout.FreeValues(q.theta_true)).transpose();
  }
  const Eigen::MatrixXd crlb = (fisher_sum / runs).inverse();
  struct Block {
    const char* name;
    int begin, size;
  };
  const Block blocks[] = {{"D", 0, 9},
                          {"b_a", 9, 3},
                          {"b_g", 12, 3},
                          {"Sigma_a log sd", 15, 3},
                          {"Sigma_a offdiag", 18, 3},
                          {"Sigma_g log sd", 21, 3},
                          {"Sigma_g offdiag", 24, 3}};
  for (const Block& b : blocks) {
    const double rmse = std::sqrt(errors.middleCols(b.begin, b.size).array().square().mean());
    const double bound = std::sqrt(crlb.diagonal().segment(b.begin, b.size).mean());
    std::printf("joint ML, %d runs: %-16s RMSE %.6f  bound %.6f  ratio %.3f\n",
                runs,
                b.name,
                rmse,
                bound,
                rmse / bound);
    EXPECT_GT(rmse / bound, 0.85) << b.name;
    EXPECT_LT(rmse / bound, 1.15) << b.name;
  }
  for (int i = 12; i < 15; ++i) {
    const double mean = errors.col(i).mean();
    std::printf("b_g[%d]: mean error %.5f, s.d. %.5f, bound %.5f\n",
                i - 12,
                mean,
                std::sqrt((errors.col(i).array() - mean).square().sum() / (runs - 1)),
                std::sqrt(crlb(i, i)));
  }
  const double joint_D = std::sqrt(errors.leftCols(9).array().square().mean());
  const double joint_b = std::sqrt(errors.middleCols(9, 3).array().square().mean());
  const double two_D = std::sqrt(two_stage.leftCols(9).array().square().mean());
  const double two_b = std::sqrt(two_stage.rightCols(3).array().square().mean());
  std::printf("same logs: RMSE D joint %.5f vs two-stage %.5f; b_a joint %.5f vs two-stage %.5f\n",
              joint_D,
              two_D,
              joint_b,
              two_b);
  EXPECT_LT(joint_D, two_D);
  EXPECT_LT(joint_b, two_b);
}

}  // namespace
}  // namespace pemcal
