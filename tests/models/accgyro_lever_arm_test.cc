// The lever-arm block accelerometer.lever_arm (accgyro_model.h): the
// kinematics against differentiated positions, the noise Jacobian, the exact
// gradient against central differences, noise-free recovery, a fit to the
// noise on fast hand turns and the identifiability of r (turns about at
// least two axes).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "apps/pemcal/commands.h"
#include "framework/identifiability.h"
#include "framework/model_fit.h"
#include "framework/rotation.h"
#include "models/accgyro/accgyro_model.h"
#include "optimizers/gauss_newton.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

using accgyro::SimulationOptions;

Eigen::Matrix3d RotationAt(double t) {
  const Eigen::Vector3d phi(0.3 * std::sin(1.1 * t), 0.5 * t * t, -0.2 * t + 0.4 * t * t * t);
  return ExpQuat<double>(phi).toRotationMatrix();
}

Eigen::Vector3d BodyRateAt(double t, double h) {
  // R^T dR/dt = [w]x for the body rate w.
  const Eigen::Matrix3d W =
      RotationAt(t).transpose() * (RotationAt(t + h) - RotationAt(t - h)) / (2.0 * h);
  return Eigen::Vector3d(W(2, 1) - W(1, 2), W(0, 2) - W(2, 0), W(1, 0) - W(0, 1)) / 2.0;
}

// p(t) = R(t) r is the path of a point at r on a body turning about the
// origin; its acceleration in the body frame, R^T p'', must be
// alpha x r + w x (w x r). The mirror image r x alpha fails.
TEST(LeverArm, AccelerationIsTheSecondDerivativeOfThePath) {
  const Eigen::Vector3d r(0.07, -0.11, 0.05);
  for (double t : {0.2, 0.9, 1.7}) {
    const double h = 1e-4;
    const Eigen::Vector3d p_dd =
        (RotationAt(t + h) * r - 2.0 * RotationAt(t) * r + RotationAt(t - h) * r) / (h * h);
    const Eigen::Vector3d a_body = RotationAt(t).transpose() * p_dd;
    const Eigen::Vector3d w = BodyRateAt(t, 1e-6);
    const Eigen::Vector3d alpha = (BodyRateAt(t + 1e-4, 1e-6) - BodyRateAt(t - 1e-4, 1e-6)) / 2e-4;
    const Eigen::Vector3d a = accgyro::LeverArmAcceleration<double>(w, alpha, r);
    EXPECT_LT((a - a_body).norm(), 1e-5 * a_body.norm()) << "t = " << t;
    const Eigen::Vector3d mirror = r.cross(alpha) + w.cross(w.cross(r));
    EXPECT_GT((mirror - a_body).norm(), 0.1 * a_body.norm()) << "t = " << t;
  }
}

TEST(LeverArm, CentripetalJacobianMatchesCentralDifferences) {
  const Eigen::Vector3d w(1.3, -0.4, 2.2), r(0.07, -0.11, 0.05);
  const Eigen::Matrix3d J = accgyro::CentripetalRateJacobian<double>(w, r);
  for (int j = 0; j < 3; ++j) {
    const Eigen::Vector3d d = Eigen::Vector3d::Unit(j) * 1e-6;
    const Eigen::Vector3d fd =
        ((w + d).cross((w + d).cross(r)) - (w - d).cross((w - d).cross(r))) / 2e-6;
    EXPECT_LT((J.col(j) - fd).norm(), 1e-8) << "column " << j;
  }
}

// The poster's protocol with smooth (hand-like) turns, started tilted so that
// every turn moves gravity in the body frame, and an accelerometer 0.1 m
// from the centre of rotation.
SimulationOptions LeverArmPoster(double acc_sigma, double gyro_sigma) {
  SimulationOptions o = testing::PosterSimulation();
  o.smooth_turns = true;
  o.initial_rpy_deg = Eigen::Vector3d(20, -30, 0);
  o.acc_sigma = acc_sigma;
  o.gyro_sigma = gyro_sigma;
  o.lever_arm = Eigen::Vector3d(0.06, -0.05, 0.06);
  return o;
}

accgyro::AccGyroConfig Free(const std::vector<std::string>& free) {
  accgyro::AccGyroConfig c;
  c.free = free;
  return c;
}

// The exact gradient through the lever-arm term and its noise in S, with
// the rate from a free gyroscope bias and gain.
TEST(LeverArm, GradientMatchesCentralDifferences) {
  const auto p = testing::MakeSimulatedProblem(LeverArmPoster(0.02, 0.003),
                                               3,
                                               false,
                                               Free({"accelerometer.gain_misalignment",
                                                     "accelerometer.bias",
                                                     "gyroscope.bias",
                                                     "gyroscope.gain_misalignment",
                                                     "accelerometer.lever_arm"}));
  ASSERT_TRUE(p.setup.filter->lever_arm_active);
  Eigen::VectorXd theta = p.theta_true;
  theta.segment<3>(accgyro::kLeverArmOffset) += Eigen::Vector3d(0.01, -0.02, 0.015);
  theta[accgyro::kGyroGainOffset + 1] += 0.01;
  theta[accgyro::kGyroGainOffset + 4] += 0.02;
  // D upper triangular (the frame gauge with both gains free).
  theta[accgyro::kGainOffset + 3] = theta[accgyro::kGainOffset + 6] =
      theta[accgyro::kGainOffset + 7] = 0.0;
  testing::ExpectGradientMatchesCentralDifferences(
      *testing::AutoDiff(p), p.setup.layout.FreeValues(theta), p.setup.layout.FreeEntryNames());
}

// Without noise the lever arm and D, b_a come back exactly from the identity
// and r = 0, on constant-rate turns: their angular acceleration is 0 at
// every sample, which the one-sided slopes find exactly next to each step of
// the rate (framework/local_slope.h), so only the centripetal term acts and
// the model is exact. (On smooth turns the slopes keep an error of order
// h^4 y^(5), which only a noise-free log would notice; FastHandTurnsFitToTheNoise
// below and the Monte Carlo of tests/models/model_selection_study_test.cc
// have them with noise.)
TEST(LeverArm, NoiseFreeLogIsRecovered) {
  SimulationOptions sim = LeverArmPoster(0.0, 0.0);
  sim.smooth_turns = false;
  const auto p = testing::MakeSimulatedProblem(
      sim,
      1,
      true,
      Free({"accelerometer.gain_misalignment", "accelerometer.bias", "accelerometer.lever_arm"}));
  const auto objective = testing::AutoDiff(p);
  Eigen::VectorXd x = p.setup.layout.FreeValues();
  ASSERT_EQ(x.tail<3>(), Eigen::Vector3d::Zero());
  const Summary s = GaussNewtonOptimizer().Minimize(*objective, &x);
  ASSERT_EQ(s.termination, TerminationType::kConverged) << s.BriefReport();
  const Eigen::VectorXd theta = p.setup.layout.Expand(x);
  const Eigen::Vector3d r = theta.segment<3>(accgyro::kLeverArmOffset);
  EXPECT_LT((r - sim.lever_arm).cwiseAbs().maxCoeff(), 1e-7) << r.transpose();
  EXPECT_LT((accgyro::GainOf(theta) - p.truth.gain).cwiseAbs().maxCoeff(), 1e-8);
  EXPECT_LT((theta.segment<3>(accgyro::kAccBiasOffset) - p.truth.acc_bias).cwiseAbs().maxCoeff(),
            1e-8);
  // The mirror: the gravity-only model on the same log is far off.
  const auto plain = testing::MakeSimulatedProblem(
      sim, 1, true, Free({"accelerometer.gain_misalignment", "accelerometer.bias"}));
  Eigen::VectorXd y = plain.setup.layout.FreeValues();
  GaussNewtonOptimizer().Minimize(*testing::AutoDiff(plain), &y);
  EXPECT_GT((accgyro::GainOf(plain.setup.layout.Expand(y)) - p.truth.gain).cwiseAbs().maxCoeff(),
            3e-3);
}

// Fast hand turns: the hand-held protocol (13 turns of 90 deg putting
// gravity along +-x, +-y, +-z) with each turn done in 0.25 s (peak 12.6
// rad/s and 150 rad/s^2), at 102.4 Hz, an accelerometer 6 cm from the
// centre of the turns and a gyroscope gain off by 1-1.5 %. With D, b_a,
// b_g, G and r free the model is the simulation's, so the fit must leave
// the innovations as white as the noise: a mean NIS near 3 and the
// estimates within their standard errors. Slopes from a line narrow enough
// to follow these turns were off by about 11 rad/s^2 RMS (framework/
// local_slope.h): on this log they left a mean NIS of 27.7 and estimates
// up to 17 standard errors off.
TEST(LeverArm, FastHandTurnsFitToTheNoise) {
  SimulationOptions sim = testing::HandHeldSimulation(0.06, 0.0);
  for (accgyro::ProfileSegment& s : sim.profile) {
    if (s.axis >= 0) s.duration_s = 0.25;
  }
  sim.sample_rate_hz = 102.4;
  sim.acc_sigma = 0.03;
  sim.gyro_sigma = 0.005;
  sim.gyro_gain << 1.01, 0.004, -0.003, -0.002, 0.99, 0.005, 0.003, -0.004, 1.015;
  accgyro::SimulatedTruth truth;
  auto log = std::make_shared<const Sequence>(accgyro::Simulate(sim, 7, &truth));
  const auto problem =
      Models().Create("accgyro")->CreateProblem(Free({"accelerometer.gain_misalignment",
                                                      "accelerometer.bias",
                                                      "gyroscope.bias",
                                                      "gyroscope.gain_misalignment",
                                                      "accelerometer.lever_arm"}),
                                                log);
  const auto objective = problem->MakeObjective(DerivativeMethod::kAutoDiff);
  Eigen::VectorXd x = problem->layout().FreeValues();
  const Summary s = GaussNewtonOptimizer().Minimize(*objective, &x);
  ASSERT_TRUE(s.IsConverged()) << s.BriefReport();
  const Eigen::VectorXd theta = problem->layout().Expand(x);
  const Diagnostics d = problem->Diagnose(theta);
  // 4 sampling s.d. of a mean of chi-square(3) values (variance 6): 0.170
  // over the 3310 samples (measured: 3.00).
  EXPECT_NEAR(d.mean_nis, 3.0, 4.0 * std::sqrt(6.0 / d.samples)) << d.samples << " samples";
  EXPECT_FALSE(AssessModelFit(d).poor) << AssessModelFit(d).reason;
  // Every free entry within 4 standard errors of the truth. The truth's D is
  // upper triangular (the frame gauge with G free), so the entries compare
  // one to one.
  double cost;
  Eigen::VectorXd g;
  Eigen::MatrixXd fisher;
  ASSERT_TRUE(objective->Evaluate(x, &cost, &g, &fisher));
  const Eigen::VectorXd se = fisher.inverse().diagonal().cwiseSqrt();
  Eigen::VectorXd full_truth = theta;
  for (int i = 0; i < 9; ++i) full_truth[accgyro::kGainOffset + i] = truth.gain(i / 3, i % 3);
  full_truth.segment<3>(accgyro::kAccBiasOffset) = truth.acc_bias;
  full_truth.segment<3>(accgyro::kLeverArmOffset) = sim.lever_arm;
  for (int i = 0; i < 9; ++i) {
    full_truth[accgyro::kGyroGainOffset + i] = truth.gyro_gain(i / 3, i % 3);
  }
  full_truth.segment<3>(accgyro::kGyroBiasOffset) = truth.gyro_bias;
  const Eigen::VectorXd z = (x - problem->layout().FreeValues(full_truth)).cwiseQuotient(se);
  const std::vector<std::string> names = problem->layout().FreeEntryNames();
  for (int i = 0; i < z.size(); ++i) EXPECT_LT(std::abs(z[i]), 4.0) << names[i];
  std::printf("fast hand turns: mean NIS %.2f, largest |error| / s.e. %.2f (%d entries)\n",
              d.mean_nis,
              z.cwiseAbs().maxCoeff(),
              static_cast<int>(z.size()));
}

// Turns about x only: r_x (along the only axis) adds nothing to the
// predicted acceleration; all that is known of it comes from the noise the
// slopes' errors put into S through r x alpha~, so its standard error is
// more than 10 times those of r_y and r_z (D and b_a known). A turn about y
// as well brings it to within 3 times of them.
TEST(LeverArm, NeedsTurnsAboutTwoAxes) {
  SimulationOptions sim = LeverArmPoster(0.02, 0.003);
  sim.profile = {
      {1.0, -1, 0.0}, {4.0, 0, 2 * M_PI}, {1.0, -1, 0.0}, {4.0, 0, -2 * M_PI}, {1.0, -1, 0.0}};
  auto standard_errors = [&](const SimulationOptions& o) {
    const auto p = testing::MakeSimulatedProblem(o, 2, true, Free({"accelerometer.lever_arm"}));
    return Eigen::Vector3d(testing::FisherAtTruth(p).inverse().diagonal().cwiseSqrt());
  };
  const Eigen::Vector3d one_axis = standard_errors(sim);
  EXPECT_GT(one_axis[0], 10.0 * std::max(one_axis[1], one_axis[2])) << one_axis.transpose();
  sim.profile.push_back({4.0, 1, 2 * M_PI});
  sim.profile.push_back({1.0, -1, 0.0});
  const Eigen::Vector3d two_axes = standard_errors(sim);
  EXPECT_LT(two_axes[0], 3.0 * std::max(two_axes[1], two_axes[2])) << two_axes.transpose();
  std::printf(
      "standard errors of r (mm): x turns only %.3f %.3f %.3f; x and y turns %.3f %.3f "
      "%.3f\n",
      1e3 * one_axis[0],
      1e3 * one_axis[1],
      1e3 * one_axis[2],
      1e3 * two_axes[0],
      1e3 * two_axes[1],
      1e3 * two_axes[2]);
}

// The misfit gate (framework/model_fit.h) on a hand-turn log with a 0.1 m
// lever arm: the gravity-only model leaves a mean NIS far above 9 (measured
// 34) and coloured innovations, and is called poor; with the lever arm free
// the same log fits (NIS near 3).
TEST(MisfitGate, FlagsTheGravityOnlyModelOnALeverArmLog) {
  SimulationOptions sim = LeverArmPoster(0.02, 0.005);
  sim.initial_rpy_deg.setZero();
  auto log = std::make_shared<const Sequence>(accgyro::Simulate(sim, 3, nullptr));
  auto fit = [&](const std::vector<std::string>& free) {
    const auto problem = Models().Create("accgyro")->CreateProblem(Free(free), log);
    Eigen::VectorXd x = problem->layout().FreeValues();
    const Summary s =
        GaussNewtonOptimizer().Minimize(*problem->MakeObjective(DerivativeMethod::kAutoDiff), &x);
    EXPECT_TRUE(s.IsConverged()) << s.BriefReport();
    return problem->Diagnose(problem->layout().Expand(x));
  };
  const Diagnostics plain = fit({"accelerometer.gain_misalignment", "accelerometer.bias"});
  EXPECT_TRUE(AssessModelFit(plain).poor) << plain.mean_nis;
  EXPECT_GT(plain.mean_nis, 3.0 * kMisfitNisFactor * 3);
  const Diagnostics lever =
      fit({"accelerometer.gain_misalignment", "accelerometer.bias", "accelerometer.lever_arm"});
  EXPECT_FALSE(AssessModelFit(lever).poor) << AssessModelFit(lever).reason;
  // 4 sampling s.d. of a mean of chi-square(3) values (variance 6): 0.245
  // over the 1600 samples (measured: 2.941).
  std::printf(
      "mean NIS with the lever arm free: %.3f (%ld samples)\n", lever.mean_nis, lever.samples);
  EXPECT_NEAR(lever.mean_nis, 3.0, 4.0 * std::sqrt(6.0 / lever.samples));
}

TEST(MisfitGate, ThresholdsOnTheDiagnostics) {
  Diagnostics d;
  d.measurement_dim = 3;
  d.samples = 1000;
  d.mean_nis = 8.9;
  d.max_autocorrelation = 0.49;
  EXPECT_FALSE(AssessModelFit(d).poor);
  d.mean_nis = 9.1;
  EXPECT_TRUE(AssessModelFit(d).poor);
  EXPECT_NE(AssessModelFit(d).reason.find("mean NIS"), std::string::npos);
  d.mean_nis = 3.0;
  d.max_autocorrelation = 0.51;
  EXPECT_TRUE(AssessModelFit(d).poor);
  EXPECT_NE(AssessModelFit(d).reason.find("white"), std::string::npos);
  // The reason names the lags the figure is of (framework/model_fit.h).
  EXPECT_NE(AssessModelFit(d).reason.find("1-10 samples"), std::string::npos);
  d.min_lag = 3;
  d.max_lag = 29;
  EXPECT_NE(AssessModelFit(d).reason.find("3-29 samples"), std::string::npos);
  d.samples = 0;  // nothing measured: no verdict
  EXPECT_FALSE(AssessModelFit(d).poor);
}

}  // namespace
}  // namespace pemcal
