// The static multi-position fit (models/imu/sphere_fit.h) and its use as the
// start of the accgyro fit (model.start: static).
#include "models/imu/sphere_fit.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "framework/rotation.h"
#include "optimizers/gauss_newton.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

// Upper-triangular D (the frame gauge of a norm-only fit) and a bias.
Eigen::Matrix3d TrueGain() {
  Eigen::Matrix3d D;
  D << 1.04, 0.02, -0.03, 0.0, 0.97, 0.04, 0.0, 0.0, 1.02;
  return D;
}
const Eigen::Vector3d kBias(0.3, -0.5, 0.2);
constexpr double kG = 9.81;

// Rest means y = D f + b for `n` gravity directions f spread over the
// sphere (a golden-angle spiral), optionally with noise of s.d. sigma.
std::vector<Eigen::Vector3d> RestMeans(int n, double sigma, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma);
  std::vector<Eigen::Vector3d> y;
  for (int j = 0; j < n; ++j) {
    const double z = 1.0 - 2.0 * (j + 0.5) / n, rho = std::sqrt(1.0 - z * z);
    const double phi = j * M_PI * (3.0 - std::sqrt(5.0));
    const Eigen::Vector3d f = kG * Eigen::Vector3d(rho * std::cos(phi), rho * std::sin(phi), z);
    Eigen::Vector3d e(noise(rng), noise(rng), noise(rng));
    y.push_back(TrueGain() * f + kBias + e);
  }
  return y;
}

TEST(SphereFit, NoiseFreeRestsGiveTheCalibrationExactly) {
  const std::vector<Eigen::Vector3d> y = RestMeans(12, 0.0, 1);
  const imu::SphereFit fit = imu::FitSphere(y, std::vector<int>(y.size(), 100), kG);
  ASSERT_TRUE(fit.ok) << fit.why;
  // Entry by entry: a transposed (lower-triangular) T or a sign slip in the
  // bias fails here by the size of the off-diagonals (1e-2).
  EXPECT_LT((fit.D - TrueGain()).cwiseAbs().maxCoeff(), 1e-9) << fit.D;
  EXPECT_LT((fit.b - kBias).cwiseAbs().maxCoeff(), 1e-9) << fit.b.transpose();
  EXPECT_LT(fit.rms_residual, 1e-9);
}

TEST(SphereFit, NoisyRestsLandWithinTheirNoise) {
  // 40 rests of 200 samples at 0.02 m/s^2: each mean carries 0.0014 m/s^2,
  // so D to about 1e-4 and b to about 1e-3; bounds 10x those.
  const std::vector<Eigen::Vector3d> y = RestMeans(40, 0.02 / std::sqrt(200.0), 2);
  const imu::SphereFit fit = imu::FitSphere(y, std::vector<int>(y.size(), 200), kG);
  ASSERT_TRUE(fit.ok) << fit.why;
  EXPECT_LT((fit.D - TrueGain()).cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_LT((fit.b - kBias).cwiseAbs().maxCoeff(), 1e-2);
}

TEST(SphereFit, SaysWhenTheRestsDoNotDetermineIt) {
  const std::vector<Eigen::Vector3d> few = RestMeans(9, 0.0, 3);
  const imu::SphereFit a = imu::FitSphere(few, std::vector<int>(few.size(), 100), kG);
  EXPECT_FALSE(a.ok);
  EXPECT_NE(a.why.find("at least 10"), std::string::npos) << a.why;
  // Gravity only in the x-y plane (turns about z alone): D's third column
  // and b_z are not seen.
  std::vector<Eigen::Vector3d> flat;
  for (int j = 0; j < 16; ++j) {
    const double phi = 2.0 * M_PI * j / 16.0;
    flat.push_back(TrueGain() * Eigen::Vector3d(kG * std::cos(phi), kG * std::sin(phi), 0.0) +
                   kBias);
  }
  const imu::SphereFit b = imu::FitSphere(flat, std::vector<int>(flat.size(), 100), kG);
  EXPECT_FALSE(b.ok);
  EXPECT_FALSE(b.why.empty());
  // The six poses +-x, +-y, +-z twice each, with the rest means' noise: 6
  // equations for 9 numbers, one direction lifted only by the noise. Said
  // as such (it used to read "did not converge in 100 iterations").
  std::mt19937_64 rng(4);
  std::normal_distribution<double> noise(0.0, 0.002);
  std::vector<Eigen::Vector3d> six;
  for (int j = 0; j < 12; ++j) {
    Eigen::Vector3d f = Eigen::Vector3d::Zero();
    f[(j / 2) % 3] = (j % 2 ? -kG : kG);
    six.push_back(TrueGain() * f + kBias + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
  }
  const imu::SphereFit c = imu::FitSphere(six, std::vector<int>(six.size(), 100), kG);
  EXPECT_FALSE(c.ok);
  EXPECT_NE(c.why.find("do not determine"), std::string::npos) << c.why;
}

// A many-pose log (turns of 60-120 deg about every axis, 2 s rests): the
// static start puts D and b_a within their noise of the truth, and the
// likelihood fit from there reaches the same optimum as from the identity,
// in fewer Gauss-Newton iterations.
TEST(StaticStart, SameOptimumInFewerIterations) {
  accgyro::SimulationOptions sim = testing::HandHeldSimulation(0.0, 0.0);
  sim.profile = {{3.0, -1, 0.0}};
  const int axes[] = {0, 1, 0, 2, 1, 0, 1, 2, 0, 1, 0, 1, 2, 0, 1};
  const double degrees[] = {60, 60, 60, 90, -60, 120, 45, -90, -45, 90, 70, -100, 60, -80, 30};
  for (int i = 0; i < 15; ++i) {
    sim.profile.push_back({1.5, axes[i], degrees[i] * M_PI / 180.0});
    sim.profile.push_back({2.0, -1, 0.0});
  }
  sim.gain = TrueGain();
  sim.acc_bias = kBias;
  accgyro::AccGyroConfig config;  // D and b_a free
  const auto fitted = testing::MakeSimulatedProblem(sim, 5, false, config);
  config.static_start = false;
  const auto nominal = testing::MakeSimulatedProblem(sim, 5, false, config);
  EXPECT_NE(fitted.setup.start_note.find("static fit"), std::string::npos)
      << fitted.setup.start_note;
  EXPECT_EQ(nominal.setup.start_note, "start: the configured D and b_a");

  Eigen::VectorXd x_fitted = fitted.setup.layout.FreeValues();
  Eigen::VectorXd x_nominal = nominal.setup.layout.FreeValues();
  const Eigen::VectorXd x_true = fitted.setup.layout.FreeValues(fitted.theta_true);
  // The start itself: within 5e-3 of the truth (its noise is about 2e-4
  // for D; the rests' means carry 0.02 / sqrt(200) m/s^2 each).
  EXPECT_LT((x_fitted - x_true).cwiseAbs().maxCoeff(), 5e-3);
  EXPECT_GT((x_nominal - x_true).cwiseAbs().maxCoeff(), 0.1);

  const auto objective = testing::AutoDiff(fitted);
  const Summary a = GaussNewtonOptimizer().Minimize(*objective, &x_fitted);
  const Summary b = GaussNewtonOptimizer().Minimize(*testing::AutoDiff(nominal), &x_nominal);
  ASSERT_EQ(a.termination, TerminationType::kConverged) << a.BriefReport();
  ASSERT_EQ(b.termination, TerminationType::kConverged) << b.BriefReport();
  std::printf("Gauss-Newton iterations: %d from the static start, %d from the identity\n",
              a.iterations,
              b.iterations);
  EXPECT_LT(a.iterations, b.iterations);
  // The same optimum: both stop within 1e-3 standard errors of it.
  double V;
  Eigen::VectorXd g;
  Eigen::MatrixXd I;
  ASSERT_TRUE(objective->Evaluate(x_fitted, &V, &g, &I));
  const Eigen::VectorXd se = I.inverse().diagonal().cwiseSqrt();
  EXPECT_LT(((x_fitted - x_nominal).array() / se.array()).abs().maxCoeff(), 3e-3);
}

}  // namespace
}  // namespace pemcal
