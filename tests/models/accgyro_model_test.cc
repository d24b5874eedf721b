// The accgyro model and its likelihood: Jacobians, noise-free consistency,
// the exact gradient, the Fisher information, the yaw gauge and the form of
// the likelihood (docs/theory.md section 9, T2-T6 and T11).
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>

#include "framework/ekf.h"
#include "framework/identifiability.h"
#include "models/accgyro/accgyro_filter.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

using accgyro::AccGyroFilter;
using accgyro::GravityMeasurement;

TEST(AccGyroModel, MeasurementJacobianMatchesLeftPerturbation) {
  Eigen::Matrix3d D;
  D << 1.05, 0.02, -0.03, 0.01, 0.96, 0.04, -0.02, 0.03, 1.02;
  const GravityMeasurement<double> meas(D, Eigen::Vector3d(0.1, -0.2, 0.15), 9.81);
  const Quat<double> q = ExpQuat<double>(Eigen::Vector3d(0.7, -0.4, 1.9));
  Eigen::Matrix3d H, unused;
  const Eigen::Vector3d y0 = meas.Predict(q, &H);
  Eigen::Matrix3d H_left, H_right;
  const double eps = 1e-6;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d d = Eigen::Vector3d::Unit(k) * eps;
    const Eigen::Vector3d yp = meas.Predict(ExpQuat<double>(d) * q, &unused);
    const Eigen::Vector3d ym = meas.Predict(ExpQuat<double>(-d) * q, &unused);
    H_left.col(k) = (yp - ym) / (2 * eps);
    H_right.col(k) = (meas.Predict(q * ExpQuat<double>(d), &unused) -
                      meas.Predict(q * ExpQuat<double>(-d), &unused)) /
                     (2 * eps);
  }
  EXPECT_LT((H - H_left).cwiseAbs().maxCoeff(), 1e-7) << H << "\n\n" << H_left;
  // Yaw about the navigation vertical is invisible to the accelerometer.
  EXPECT_EQ(H.col(2), Eigen::Vector3d::Zero());
  // The mirror image (a body-frame deviation) is a different Jacobian.
  EXPECT_GT((H - H_right).cwiseAbs().maxCoeff(), 1.0);
  EXPECT_LT((y0 - (D * q.toRotationMatrix().transpose() * Eigen::Vector3d(0, 0, 9.81) +
                   Eigen::Vector3d(0.1, -0.2, 0.15)))
                .norm(),
            1e-14);
}

// Records innovations (double).
struct InnovationLog {
  std::vector<double> e_max, log_det;
  double auxiliary_max_e = 0.0, auxiliary_half_log_det = 0.0;
  void Auxiliary(int, const Innovation<double, 3>& inn) {
    auxiliary_max_e = std::max(auxiliary_max_e, inn.e.cwiseAbs().maxCoeff());
    auxiliary_half_log_det += 0.5 * inn.log_det_S;
  }
  void operator()(int, const Innovation<double, 3>& inn) {
    e_max.push_back(inn.e.cwiseAbs().maxCoeff());
    log_det.push_back(inn.log_det_S);
  }
};

// GyroIntegration declares kHoldsAtZeroPeriod, so the filter skips its steps
// of dt = 0 (the rests when the attitude is held there): such a step must
// leave the attitude as it is, with no process noise. A gyroscope sample far
// from zero shows that dt, not the rate, is what holds it.
TEST(AccGyroModel, AZeroPeriodStepHoldsTheAttitude) {
  static_assert(accgyro::GyroIntegration<double>::kHoldsAtZeroPeriod);
  const Eigen::Vector3d bias(0.01, -0.02, 0.03);
  const Eigen::Matrix3d gain_inverse = Eigen::Matrix3d::Identity() * 0.98;
  const accgyro::GyroIntegration<double> process(
      bias, gain_inverse, Eigen::Matrix3d::Identity() * 1e-4);
  const Eigen::Quaterniond q =
      Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, -2, 0.5).normalized()));
  Eigen::Matrix3d F, Q;
  const Eigen::Quaterniond held =
      process.Propagate(q, Eigen::Vector3d(2.0, -1.0, 3.0), 0.0, &F, &Q);
  EXPECT_LT((held.coeffs() - q.coeffs()).lpNorm<Eigen::Infinity>(), 1e-15);
  EXPECT_EQ(Q, Eigen::Matrix3d::Zero());
  EXPECT_EQ(F, Eigen::Matrix3d::Identity());
  // The mirror: the same sample over 10 ms turns the attitude.
  const Eigen::Quaterniond turned =
      process.Propagate(q, Eigen::Vector3d(2.0, -1.0, 3.0), 0.01, &F, &Q);
  EXPECT_GT((turned.coeffs() - q.coeffs()).lpNorm<Eigen::Infinity>(), 1e-3);
}

TEST(AccGyroModel, NoiseFreeDataHasZeroInnovationsAtTheTruth) {
  accgyro::SimulationOptions sim = testing::PosterSimulation();
  sim.acc_sigma = 0.0;
  sim.gyro_sigma = 0.0;
  const auto p = testing::MakeSimulatedProblem(sim, 1, /*known_nuisance=*/true);
  InnovationLog log;
  double V;
  ASSERT_TRUE(p.cost->Evaluate(p.theta_true.data(), &V, log));
  double max_e = 0.0, half_log_det = 0.0;
  for (std::size_t k = 0; k < log.e_max.size(); ++k) {
    max_e = std::max(max_e, log.e_max[k]);
    half_log_det += 0.5 * log.log_det[k];
  }
  EXPECT_LT(max_e, 1e-10);
  EXPECT_LT(log.auxiliary_max_e, 1e-15);  // the rest gyroscope residuals y_g - b_g
  // V reduces to 1/2 sum log det S when every innovation is zero.
  EXPECT_NEAR(V, half_log_det + log.auxiliary_half_log_det, 1e-9 * std::abs(V));
  EXPECT_EQ(static_cast<int>(log.e_max.size()), p.log->size());
}

TEST(AccGyroModel, AutodiffGradientMatchesCentralDifferences) {
  // Noisy data, N >= 1000, theta away from the truth, every block free.
  accgyro::AccGyroConfig config;
  config.free = {"accelerometer.gain_misalignment", "accelerometer.bias", "gyroscope.bias"};
  const auto p = testing::MakeSimulatedProblem(testing::PosterSimulation(), 7, false, config);
  ASSERT_GE(p.log->size(), 1000);
  const auto objective = testing::AutoDiff(p);
  ASSERT_EQ(objective->NumParameters(), 15);
  Eigen::VectorXd x = p.setup.layout.FreeValues(p.theta_true);
  for (int i = 0; i < x.size(); ++i) x[i] += 0.01 * std::sin(1.0 + i);  // off the truth
  testing::ExpectGradientMatchesCentralDifferences(*objective, x, p.setup.layout.FreeEntryNames());
  double V;
  Eigen::VectorXd g;
  ASSERT_TRUE(objective->Evaluate(x, &V, &g, nullptr));
  const Eigen::VectorXd fd = testing::CentralGradient(
      [&](const Eigen::VectorXd& xi) {
        double v;
        EXPECT_TRUE(objective->Evaluate(xi, &v, nullptr, nullptr));
        return v;
      },
      x,
      1e-5);
  // A checker that cannot fail is no checker: a 1e-4 relative error in one
  // entry of the gradient is detected at this tolerance.
  Eigen::VectorXd wrong = g;
  wrong[3] *= 1.0 + 1e-4;
  EXPECT_GT(std::abs(wrong[3] - fd[3]), 1e-6 * std::max(1.0, std::abs(wrong[3])));
}

TEST(AccGyroModel, FisherIsSymmetricPsdAndMatchesFiniteDifferenceSensitivities) {
  const auto p = testing::MakeSimulatedProblem(testing::PosterSimulation(), 11, true);
  const Eigen::VectorXd x = p.setup.layout.FreeValues(p.theta_true);
  double V1, V2;
  Eigen::VectorXd g1, g2;
  Eigen::MatrixXd F1, F2;
  ASSERT_TRUE(testing::AutoDiff(p)->Evaluate(x, &V1, &g1, &F1));
  ASSERT_TRUE(testing::NumericDiff(p)->Evaluate(x, &V2, &g2, &F2));
  EXPECT_DOUBLE_EQ(V1, V2);
  EXPECT_LT((F1 - F1.transpose()).cwiseAbs().maxCoeff(), 1e-9 * F1.cwiseAbs().maxCoeff());
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(F1);
  EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);
  // Forward differences (h = 1e-5) carry O(h) truncation error.
  EXPECT_LT((F1 - F2).cwiseAbs().maxCoeff(), 1e-3 * F1.cwiseAbs().maxCoeff());
  EXPECT_LT((g1 - g2).cwiseAbs().maxCoeff(), 1e-5 * std::max(1.0, g1.cwiseAbs().maxCoeff()));
}

// Relative eigenvalue spread of the Fisher information at the truth (noise-
// free data linearise at the truth, docs/theory.md section 5.1).
Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> FisherEigen(
    const std::vector<accgyro::ProfileSegment>& profile, const Eigen::Vector3d& rpy_deg) {
  accgyro::SimulationOptions sim = testing::PosterSimulation();
  sim.profile = profile;
  sim.initial_rpy_deg = rpy_deg;
  const auto p = testing::MakeSimulatedProblem(sim, 5, true);
  return Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(testing::FisherAtTruth(p));
}

TEST(AccGyroModel, FisherRankFollowsTheMotion) {
  const double turn = 2 * M_PI;
  const auto xyz =
      FisherEigen(accgyro::SimulationOptions::PosterProfile(), Eigen::Vector3d::Zero());
  EXPECT_GT(xyz.eigenvalues().minCoeff() / xyz.eigenvalues().maxCoeff(), 1e-4);
  // A turn about the vertical from level: the accelerometer sees one pose.
  const auto z_only =
      FisherEigen({{1.0, -1, 0}, {4.0, 2, turn}, {1.0, -1, 0}}, Eigen::Vector3d::Zero());
  EXPECT_LT(z_only.eigenvalues().minCoeff() / z_only.eigenvalues().maxCoeff(), 1e-8);
  // Only about body x: the gravity component along body x never changes, so
  // a constant error in it (a tilt about body y, kept by the turn) is
  // confused with a bias along D e_x ~ e_x. With the initial tilt tied to the
  // rest mean, the weakest direction is the accelerometer bias along x
  // (entry 9); for a turn about y it would be entry 10.
  const auto x_only =
      FisherEigen({{1.0, -1, 0}, {4.0, 0, turn}, {1.0, -1, 0}}, Eigen::Vector3d::Zero());
  EXPECT_LT(x_only.eigenvalues()[0] / xyz.eigenvalues()[0], 1e-2);
  EXPECT_GT(std::abs(x_only.eigenvectors().col(0)[9]), 0.9)
      << x_only.eigenvectors().col(0).transpose();
  const auto y_only =
      FisherEigen({{1.0, -1, 0}, {4.0, 1, turn}, {1.0, -1, 0}}, Eigen::Vector3d::Zero());
  EXPECT_GT(std::abs(y_only.eigenvectors().col(0)[10]), 0.9)
      << y_only.eigenvectors().col(0).transpose();
}

// Runs the filter by hand from a given initial state (for the gauge test).
double CostFrom(const AccGyroFilter& f, const Eigen::VectorXd& theta, const Quat<double>& q0) {
  const auto sys = f.MakeSystem(theta.data());
  NullSink none;
  ErrorStateEkf<accgyro::GyroIntegration<double>> ekf(sys.process, f.ekf);
  Eigen::Matrix3d P0 = Eigen::Matrix3d::Zero();
  P0(0, 0) = P0(1, 1) = f.parts[0].tilt_variance;
  P0(2, 2) = f.yaw_variance;
  ekf.Reset(q0, P0);
  double V = 0.0;
  const SampleRange r = f.parts[0].range;
  for (int k = r.begin; k < r.end; ++k) {
    Innovation<double, 3> inn;
    EXPECT_TRUE(
        ekf.Update(sys.measurement, f.Measurement(k), f.MeasurementNoise<double>(sys, k), &inn));
    V += 0.5 * (inn.mahalanobis2 + inn.log_det_S);
    if (k + 1 < r.end) ekf.Predict(f.Input(k), f.Period(k));
  }
  EXPECT_TRUE(f.AuxiliaryCost(sys, &V, none));
  return V;
}

TEST(AccGyroModel, YawOfTheInitialStateIsAGauge) {
  // Anisotropic gyroscope noise makes Q depend on the attitude, which the
  // gauge must survive as well.
  auto p = testing::MakeSimulatedProblem(testing::PosterSimulation(), 2, false);
  AccGyroFilter& f = *p.setup.filter;
  f.ekf.rest_batching = false;  // CostFrom updates sample by sample
  const Eigen::VectorXd theta = accgyro::PackTheta(p.truth.gain,
                                                   p.truth.acc_bias,
                                                   p.truth.gyro_bias,
                                                   Eigen::Matrix3d::Identity() * 0.09,
                                                   Eigen::Vector3d(0.01, 0.02, 0.005).asDiagonal());
  const auto sys = f.MakeSystem(theta.data());
  Quat<double> q0;
  Eigen::Matrix3d P0;
  ASSERT_TRUE(f.InitialState(0, sys, &q0, &P0));
  const double V0 = CostFrom(f, theta, q0);
  double V_cost;
  ASSERT_TRUE(p.cost->Evaluate(theta.data(), &V_cost));
  EXPECT_NEAR(V0, V_cost, 1e-9 * std::abs(V0));
  for (double yaw : {0.7, -2.0, 3.0}) {
    const Quat<double> q_yawed = ExpQuat<double>(Eigen::Vector3d(0, 0, yaw)) * q0;
    EXPECT_NEAR(CostFrom(f, theta, q_yawed), V0, 1e-9 * std::abs(V0)) << yaw;
  }
  // A tilt change is not a gauge: it changes V.
  const Quat<double> q_tilted = ExpQuat<double>(Eigen::Vector3d(0.05, 0, 0)) * q0;
  EXPECT_GT(std::abs(CostFrom(f, theta, q_tilted) - V0), 1.0);
}

TEST(AccGyroModel, LikelihoodOfOneSampleByHand) {
  // One sample: V = 1/2 (e^T S^-1 e + log det S) with S = H P0 H^T + Sigma_a.
  auto log = std::make_shared<Sequence>();
  log->t = {0.0};
  log->acc = {Eigen::Vector3d(0.3, -0.2, 9.7)};
  log->gyro = {Eigen::Vector3d::Zero()};
  log->parts = {{0, 1}};
  AccGyroFilter f;
  f.log = log;
  const Eigen::Matrix3d acc_cov = Eigen::Vector3d(0.04, 0.09, 0.01).asDiagonal();
  f.parts = {{{0, 1}, Eigen::Vector3d(0.1, 0.2, 9.8), 0.02}};
  Eigen::Matrix3d D;
  D << 1.02, 0.01, 0.0, -0.02, 0.98, 0.03, 0.0, 0.01, 1.01;
  const Eigen::Vector3d b(0.05, -0.1, 0.2);
  const Eigen::VectorXd theta = accgyro::PackTheta(D, b, Eigen::Vector3d::Zero(), acc_cov);
  accgyro::AccGyroCost cost(std::make_shared<AccGyroFilter>(f));
  double V;
  ASSERT_TRUE(cost.Evaluate(theta.data(), &V));

  const Eigen::Vector3d up = D.inverse() * (Eigen::Vector3d(0.1, 0.2, 9.8) - b);
  const Quat<double> q0 = TiltFromUp<double>(up);
  const Eigen::Matrix3d Rt = q0.toRotationMatrix().transpose();
  const Eigen::Vector3d fn(0, 0, 9.81);
  const Eigen::Vector3d e = log->acc[0] - (D * Rt * fn + b);
  const Eigen::Matrix3d H = D * Rt * Skew<double>(fn);
  const Eigen::Matrix3d P0 = Eigen::Vector3d(0.02, 0.02, 1.0).asDiagonal();
  const Eigen::Matrix3d S = H * P0 * H.transpose() + acc_cov;
  const double by_hand = 0.5 * (e.dot(S.inverse() * e) + std::log(S.determinant()));
  EXPECT_NEAR(V, by_hand, 1e-12 * std::abs(by_hand));
  // The unhalved log det (the poster's print) is a different number.
  const double unhalved = 0.5 * e.dot(S.inverse() * e) + std::log(S.determinant());
  EXPECT_GT(std::abs(V - unhalved), 1.0);
}

}  // namespace
}  // namespace pemcal

namespace pemcal {
namespace {

// The identifiability verdict on the Fisher information at the truth.
IdentifiabilityReport VerdictFor(const std::vector<accgyro::ProfileSegment>& profile,
                                 const Eigen::Vector3d& rpy_deg) {
  accgyro::SimulationOptions sim = testing::PosterSimulation();
  sim.profile = profile;
  sim.initial_rpy_deg = rpy_deg;
  const auto p = testing::MakeSimulatedProblem(sim, 5, true);
  return AnalyzeIdentifiability(testing::FisherAtTruth(p), p.setup.layout.FreeEntryNames());
}

TEST(AccGyroIdentifiability, FlagsATurnAboutTheVerticalOnly) {
  const IdentifiabilityReport r =
      VerdictFor({{1.0, -1, 0}, {4.0, 2, 2 * M_PI}, {1.0, -1, 0}}, Eigen::Vector3d::Zero());
  EXPECT_FALSE(r.identifiable);
  ASSERT_FALSE(r.weak.empty());
  std::printf("z only: smallest scaled eigenvalue %.3g, weak directions %zu, first involves %s\n",
              r.eigenvalues[0],
              r.weak.size(),
              r.weak[0].involved[0].first.c_str());
}

TEST(AccGyroIdentifiability, PassesOneTurnAboutEachAxisFromARandomStart) {
  for (const Eigen::Vector3d& rpy : {Eigen::Vector3d(37, -21, 80),
                                     Eigen::Vector3d(-120, 15, -30),
                                     Eigen::Vector3d(5, 60, 200)}) {
    const IdentifiabilityReport r = VerdictFor(accgyro::SimulationOptions::PosterProfile(), rpy);
    EXPECT_TRUE(r.identifiable) << rpy.transpose() << ": smallest " << r.eigenvalues[0];
    std::printf("xyz from %g %g %g: smallest scaled eigenvalue %.3g\n",
                rpy.x(),
                rpy.y(),
                rpy.z(),
                r.eigenvalues[0]);
  }
}

// Held runs (framework/held_runs.h) on the accgyro filter: the rests of a
// hand-held log (2 s at rest between turns) entered through their mean and
// scatter after a prefix of 16 samples (a shorter prefix than the default,
// so more of each rest is batched and the check is harsher) against one
// update per sample. The attitude model is nonlinear, so the two likelihoods
// differ by the second-order terms of corrections at the noise level; what
// matters is how far that moves the estimate: the Newton step between the
// two gradients, I^-1 (g_batched - g_sequential), in standard errors. On
// this log it is about 2e-4 of a standard error; 0.01 is the bound (a mean
// update with R instead of R / n, n times too little information from each
// rest, moves it by many standard errors).
TEST(AccGyroModel, BatchedRestsMoveTheEstimateByFarLessThanItsStandardError) {
  accgyro::AccGyroConfig config;
  config.free = {"accelerometer.gain_misalignment",
                 "accelerometer.bias",
                 "gyroscope.bias",
                 "gyroscope.gain_misalignment"};
  auto p = testing::MakeSimulatedProblem(testing::HandHeldSimulation(0.0, 0.0), 3, false, config);
  accgyro::AccGyroFilter& f = *p.setup.filter;
  const Eigen::VectorXd x = p.setup.layout.FreeValues(p.theta_true);
  const auto objective = testing::AutoDiff(p);
  double V_b, V_s;
  Eigen::VectorXd g_b, g_s;
  Eigen::MatrixXd I_b, I_s;
  f.ekf.rest_batching_prefix = 16;
  ASSERT_TRUE(objective->Evaluate(x, &V_b, &g_b, &I_b));
  objective->ForgetCache();
  f.ekf.rest_batching = false;
  ASSERT_TRUE(objective->Evaluate(x, &V_s, &g_s, &I_s));
  const Eigen::MatrixXd C = I_s.inverse();
  const Eigen::VectorXd shift = C * (g_b - g_s);
  double worst = 0.0;
  for (int i = 0; i < shift.size(); ++i) {
    worst = std::max(worst, std::abs(shift[i]) / std::sqrt(C(i, i)));
  }
  // The Fisher information: the same to 6e-5 of each entry's scale here (the
  // data-dependent parts of the innovation derivatives differ); bound 5e-3.
  double fisher = 0.0;
  for (int i = 0; i < I_s.rows(); ++i) {
    for (int j = 0; j < I_s.cols(); ++j) {
      fisher = std::max(fisher, std::abs(I_b(i, j) - I_s(i, j)) / std::sqrt(I_s(i, i) * I_s(j, j)));
    }
  }
  std::printf("batched rests: cost %.6f vs %.6f, estimate shift %.2e s.e., Fisher %.2e\n",
              V_b,
              V_s,
              worst,
              fisher);
  EXPECT_LT(worst, 0.01);
  EXPECT_LT(fisher, 5e-3);
  EXPECT_NEAR(V_b, V_s, 1e-6 * std::abs(V_s));
}

}  // namespace
}  // namespace pemcal
