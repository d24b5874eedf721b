// The score outer product J = sum_t s_t s_t^T (framework/score_sink.h) and
// the sandwich covariance (framework/sandwich.h): J against central
// differences of every per-sample term of the cost, E[J] = I at the truth of
// a correct model, and the algebra of I^-1 J I^-1.
#include "framework/score_sink.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/QR>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "framework/fisher_sink.h"
#include "framework/sandwich.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

// A sample's score is 1/2 (d mahalanobis2 + d log_det_S), whatever else the
// innovation carries; filter and auxiliary terms count alike.
TEST(ScoreSink, SumsOuterProductsOfHalfTheDerivativeLanes) {
  using Dx = Dual<2>;
  LockstepGram gram(2, 1, 1);
  Eigen::RowVector2d score_sum = Eigen::RowVector2d::Zero();
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  Eigen::Matrix2d outer = Eigen::Matrix2d::Zero();
  // More samples than a window holds, so that windows are folded mid-way.
  ASSERT_TRUE(gram.Run({0}, {2}, [&](int, LockstepGram::Writer* out) {
    ScoreSink<2> sink(out);
    for (int k = 0; k < 2 * LockstepGram::kWindowRows + 75; ++k) {
      Innovation<Dx, 1> inn;
      inn.e[0] = Dx(0.3, 0);  // not read: the lanes of e and S enter through
      inn.S(0, 0) = Dx(2.0);  // mahalanobis2 and log_det_S
      inn.L(0, 0) = Dx(std::sqrt(2.0));
      inn.mahalanobis2 = Dx(0.045);
      inn.mahalanobis2.v << std::sin(k), 0.5 * k;
      inn.log_det_S = Dx(std::log(2.0));
      inn.log_det_S.v << 1.0, -std::cos(k);
      const Eigen::Vector2d s(0.5 * (std::sin(k) + 1.0), 0.5 * (0.5 * k - std::cos(k)));
      sum += s;
      outer += s * s.transpose();
      if (k % 2 == 0) {
        sink(k, inn);
      } else {
        sink.Auxiliary(k, inn);
      }
    }
    score_sum = sink.score_sum();
    return true;
  }));
  EXPECT_LT((gram.Sum() - outer).cwiseAbs().maxCoeff(), 1e-12 * outer.norm());
  EXPECT_LT((score_sum.transpose() - sum).norm(), 1e-12 * sum.norm());
  // Asking twice gives the same sum.
  EXPECT_TRUE(gram.Sum() == gram.Sum());
}

// Each term l_t = 1/2 (mahalanobis2 + log_det_S) of one double pass, split
// into its two halves, in the order of the pass (the filter's innovations,
// then the auxiliary terms).
struct TermSink {
  std::vector<double> mahalanobis_half, log_det_half;
  template <int M>
  void operator()(int /*k*/, const Innovation<double, M>& inn) {
    mahalanobis_half.push_back(0.5 * inn.mahalanobis2);
    log_det_half.push_back(0.5 * inn.log_det_S);
  }
  template <int M>
  void Auxiliary(int k, const Innovation<double, M>& inn) {
    (*this)(k, inn);
  }
};

TermSink Terms(const testing::SimulatedProblem& p, const Eigen::VectorXd& x) {
  const Eigen::VectorXd theta = p.setup.layout.Expand(x);
  TermSink sink;
  double V;
  EXPECT_TRUE(p.cost->Evaluate(theta.data(), &V, sink));
  return sink;
}

// Per-sample scores by central differences (T x n): entry (t, i) is
// (l_t(x + h_i e_i) - l_t(x - h_i e_i)) / (2 h_i), h_i = h max(1, |x_i|).
// With mahalanobis_only, of the e^T S^-1 e half alone (a score that forgets
// the log det S term), to show that the comparison below would notice.
Eigen::MatrixXd CentralScores(const testing::SimulatedProblem& p,
                              const Eigen::VectorXd& x,
                              double h,
                              bool mahalanobis_only = false) {
  const int n = static_cast<int>(x.size());
  Eigen::MatrixXd scores;
  for (int i = 0; i < n; ++i) {
    const double step = h * std::max(1.0, std::abs(x[i]));
    Eigen::VectorXd xp = x, xm = x;
    xp[i] += step;
    xm[i] -= step;
    const TermSink plus = Terms(p, xp), minus = Terms(p, xm);
    const int T = static_cast<int>(plus.mahalanobis_half.size());
    EXPECT_EQ(static_cast<int>(minus.mahalanobis_half.size()), T);
    if (i == 0) scores.resize(T, n);
    for (int t = 0; t < T; ++t) {
      double d = plus.mahalanobis_half[t] - minus.mahalanobis_half[t];
      if (!mahalanobis_only) d += plus.log_det_half[t] - minus.log_det_half[t];
      scores(t, i) = d / (2.0 * step);
    }
  }
  return scores;
}

// Largest |A - B| entry relative to sqrt(B_ii B_jj): the scale of each entry
// of a covariance-like matrix whatever the units of the two parameters, and
// meaningful for off-diagonal entries near zero.
double ScaledMaxDifference(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) {
  double worst = 0.0;
  for (int i = 0; i < B.rows(); ++i) {
    for (int j = 0; j < B.cols(); ++j) {
      worst = std::max(worst, std::abs(A(i, j) - B(i, j)) / std::sqrt(B(i, i) * B(j, j)));
    }
  }
  return worst;
}

// J from one dual-number pass equals sum_t s_t s_t^T with every s_t from central
// differences of its own term. Noisy data off the truth, with blocks free
// whose lanes reach every part of the score: D and b_a (mostly through e_t),
// the accelerometer noise (through log det S_t) and the gyroscope bias and
// noise (through the filter's propagation and the auxiliary rest terms).
TEST(ScoreOuterProduct, MatchesCentralDifferencesOfEveryPerSampleTerm) {
  accgyro::AccGyroConfig config;
  config.free = {"accelerometer.gain_misalignment",
                 "accelerometer.bias",
                 "gyroscope.bias",
                 "accelerometer.noise_log_sd",
                 "gyroscope.noise_log_sd"};
  const auto p = testing::MakeSimulatedProblem(testing::PosterSimulation(), 7, false, config);
  // The per-sample terms are the subject: every pass one update per sample
  // (the score sink always sees them; the cost passes would batch the rests).
  p.setup.filter->ekf.rest_batching = false;
  const auto objective = testing::AutoDiff(p);
  ASSERT_EQ(objective->NumParameters(), 21);  // Dual width 24: unused lanes stay out of J
  Eigen::VectorXd x = p.setup.layout.FreeValues(p.theta_true);
  for (int i = 0; i < x.size(); ++i) x[i] += 0.01 * std::sin(1.0 + i);  // off the truth
  Eigen::MatrixXd J;
  ASSERT_TRUE(objective->ScoreOuterProduct(x, &J));
  ASSERT_EQ(J.rows(), 21);
  ASSERT_EQ(J.cols(), 21);

  // The recorded terms are the whole cost, auxiliary terms included (so
  // that the differences below see every term the sink should).
  const TermSink at_x = Terms(p, x);
  double V;
  ASSERT_TRUE(objective->Evaluate(x, &V, nullptr, nullptr));
  double sum = 0.0;
  for (std::size_t t = 0; t < at_x.mahalanobis_half.size(); ++t) {
    sum += at_x.mahalanobis_half[t] + at_x.log_det_half[t];
  }
  EXPECT_NEAR(sum, V, 1e-12 * std::abs(V));
  // The rest terms are there.
  ASSERT_GT(at_x.mahalanobis_half.size(), static_cast<std::size_t>(p.log->size()));

  // Tolerance: with h = 1e-5 the central difference of one term has a
  // truncation error of h^2 l'''/6 (about 1e-10 relative for these smooth
  // terms) and a rounding error of eps |l_t| / h (about 1e-10 absolute, for
  // scores of order 1 and more), so each product s_ti s_tj, and the sum J,
  // is good to about 1e-9 of sqrt(J_ii J_jj). 1e-6 leaves three orders of
  // margin and still fails on any real slip (below: forgetting the log det
  // half of the score moves J by far more).
  const double tolerance = 1e-6;
  const Eigen::MatrixXd scores = CentralScores(p, x, 1e-5);
  const Eigen::MatrixXd J_fd = scores.transpose() * scores;
  const double error = ScaledMaxDifference(J, J_fd);
  std::printf("score outer product vs central differences: %.2e of sqrt(J_ii J_jj)\n", error);
  EXPECT_LT(error, tolerance);
  // The scores sum to the gradient.
  Eigen::VectorXd g;
  ASSERT_TRUE(objective->Evaluate(x, &V, &g, nullptr));
  const Eigen::VectorXd score_sum = scores.colwise().sum().transpose();
  for (int i = 0; i < g.size(); ++i) {
    EXPECT_NEAR(score_sum[i], g[i], 1e-6 * std::sqrt(J(i, i))) << "parameter " << i;
  }
  const Eigen::MatrixXd wrong = CentralScores(p, x, 1e-5, /*mahalanobis_only=*/true);
  EXPECT_GT(ScaledMaxDifference(J, wrong.transpose() * wrong), 1e3 * tolerance);
}

// Records the per-sample Fisher information I_t = G_t^T G_t (FisherRows) of
// a dual-number pass.
template <int N>
struct PerSampleFisherSink {
  std::vector<Eigen::Matrix<double, N, N>> terms;
  template <int M>
  void operator()(int /*k*/, const Innovation<Dual<N>, M>& inn) {
    const auto G = FisherRows<N, M>(inn);
    terms.push_back(G.transpose() * G);
  }
  template <int M>
  void Auxiliary(int k, const Innovation<Dual<N>, M>& inn) {
    (*this)(k, inn);
  }
};

// At the truth of a correct model the scores are martingale differences
// whose conditional covariance is the per-sample Fisher information I_t
// (that is what FisherSink sums), so E[J] = I and r = trace(I^-1 J) / n has
// mean 1. Its spread: with z_t = I^-1/2 s_t, r = sum_t |z_t|^2 / n, and for
// Gaussian scores Var |z_t|^2 = 2 tr(C_t^2), C_t = I^-1/2 I_t I^-1/2, so
//   sd(r) = sqrt(2 sum_t tr(C_t^2)) / n = sqrt(2 / (n T_eff)),
// with T_eff = n / sum_t tr(C_t^2) the effective number of samples: T itself
// if every sample carried an equal share of the information, fewer when some
// carry more (here about 1/4 of T: the turns carry most of it). The scores of
// D and b_a are nearly linear in e_t, hence nearly Gaussian: over 100 seeds
// (r - 1) / sd(r) had a s.d. of 0.96 with one pass of the profile and 0.99
// with three. The band is 4 s.d. either way (about 7 % with three passes):
// a missing 1/2 in the score gives r = 4, a missing log det half an r far
// from 1.
TEST(ScoreOuterProduct, ExpectationIsTheFisherInformationAtTheTruth) {
  // Known nuisance parameters: the model is then exactly the simulated one.
  constexpr int kN = 12;
  accgyro::SimulationOptions sim = testing::PosterSimulation();
  sim.repeat = 3;  // T_eff about 500
  const auto p = testing::MakeSimulatedProblem(sim, 21, true);
  // I summed sample by sample below: the Fisher pass without held-run batches.
  p.setup.filter->ekf.rest_batching = false;
  const auto objective = testing::AutoDiff(p);
  ASSERT_EQ(objective->NumParameters(), kN);
  const Eigen::VectorXd x = p.setup.layout.FreeValues(p.theta_true);
  double V;
  Eigen::VectorXd g;
  Eigen::MatrixXd I, J;
  ASSERT_TRUE(objective->Evaluate(x, &V, &g, &I));
  ASSERT_TRUE(objective->ScoreOuterProduct(x, &J));
  const Eigen::LLT<Eigen::MatrixXd> llt(I);
  ASSERT_EQ(llt.info(), Eigen::Success);
  const double r = llt.solve(J).trace() / kN;

  // T_eff from the per-sample Fisher information.
  using Dx = Dual<kN>;
  const Eigen::VectorXd theta = p.setup.layout.Expand(x);
  std::vector<Dx> th(theta.size());
  for (int i = 0; i < theta.size(); ++i) th[i] = Dx(theta[i]);
  const std::vector<int> free = p.setup.layout.FreeIndices();
  for (int j = 0; j < kN; ++j) th[free[j]].v[j] = 1.0;
  PerSampleFisherSink<kN> sink;
  Dx VJ;
  ASSERT_TRUE(p.cost->Evaluate(th.data(), &VJ, sink));
  Eigen::MatrixXd I_sum = Eigen::MatrixXd::Zero(kN, kN);
  double sum_tr_c2 = 0.0;
  for (const auto& It : sink.terms) {
    I_sum += It;
    const Eigen::MatrixXd C = llt.solve(Eigen::MatrixXd(It));  // similar to C_t
    sum_tr_c2 += (C * C).trace();
  }
  EXPECT_LT(ScaledMaxDifference(I_sum, I), 1e-9);  // the same I, sample by sample
  const double T_eff = kN / sum_tr_c2;
  const double sd = std::sqrt(2.0 / (kN * T_eff));
  std::printf("trace(I^-1 J)/n = %.4f; T = %zu samples, T_eff = %.0f, sd %.4f\n",
              r,
              sink.terms.size(),
              T_eff,
              sd);
  EXPECT_GT(T_eff, 300.0);  // else the band below would be too wide to mean much
  EXPECT_GT(r, 1.0 - 4.0 * sd);
  EXPECT_LT(r, 1.0 + 4.0 * sd);
}

// Random symmetric positive definite matrix with eigenvalues in [1, 1e3].
Eigen::MatrixXd RandomSpd(int n, unsigned seed) {
  std::srand(seed);
  const Eigen::MatrixXd A = Eigen::MatrixXd::Random(n, n);
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(A);
  const Eigen::MatrixXd Q = qr.householderQ();
  Eigen::VectorXd lambda(n);
  for (int i = 0; i < n; ++i) lambda[i] = std::pow(1e3, static_cast<double>(i) / (n - 1));
  return Q * lambda.asDiagonal() * Q.transpose();
}

TEST(SandwichCovariance, IsTheInverseWhenTheMeatIsTheBread) {
  const Eigen::MatrixXd I = RandomSpd(12, 3);
  const Eigen::MatrixXd inverse = I.inverse();
  const Eigen::MatrixXd C = SandwichCovariance(I, I);
  // Condition number 1e3: the solves are good to about 1e3 eps.
  EXPECT_LT((C - inverse).cwiseAbs().maxCoeff(), 1e-11 * inverse.cwiseAbs().maxCoeff());
  EXPECT_EQ(C, C.transpose());
  // Any other meat: I^-1 J I^-1 by the explicit inverse.
  const Eigen::MatrixXd J = RandomSpd(12, 4);
  const Eigen::MatrixXd expected = inverse * J * inverse;
  EXPECT_LT((SandwichCovariance(I, J) - expected).cwiseAbs().maxCoeff(),
            1e-10 * expected.cwiseAbs().maxCoeff());
}

TEST(SandwichCovariance, IsNaNWhenTheFisherInformationIsNotPositiveDefinite) {
  const Eigen::MatrixXd J = RandomSpd(5, 5);
  // Singular: one parameter the data do not see (a zero row and column, so
  // that the zero pivot is exact rather than a rounding residue).
  Eigen::MatrixXd I = J;
  I.row(2).setZero();
  I.col(2).setZero();
  const Eigen::MatrixXd C = SandwichCovariance(I, J);
  ASSERT_EQ(C.rows(), 5);
  ASSERT_EQ(C.cols(), 5);
  EXPECT_TRUE(C.array().isNaN().all());
  // Indefinite.
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(J);
  Eigen::VectorXd lambda = eig.eigenvalues();
  lambda[0] = -1.0;
  I = eig.eigenvectors() * lambda.asDiagonal() * eig.eigenvectors().transpose();
  EXPECT_TRUE(SandwichCovariance(I, J).array().isNaN().all());
  EXPECT_TRUE(
      SandwichCovariance(RandomSpd(5, 6), Eigen::MatrixXd::Identity(4, 4)).array().isNaN().all());
}

}  // namespace
}  // namespace pemcal
