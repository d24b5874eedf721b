#include "tests/test_utils/test_utils.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "framework/autodiff_objective.h"
#include "framework/numeric_diff_objective.h"

namespace pemcal {
namespace testing {

accgyro::SimulationOptions PosterSimulation() {
  accgyro::SimulationOptions o;
  o.profile = accgyro::SimulationOptions::PosterProfile();
  o.acc_sigma = 0.3;
  o.gyro_sigma = 0.1;
  o.gain << 1.05, 0.02, -0.03, 0.01, 0.96, 0.04, -0.02, 0.03, 1.02;
  o.acc_bias = Eigen::Vector3d(0.1, -0.2, 0.15);
  o.gyro_bias = Eigen::Vector3d(0.01, -0.02, 0.015);
  return o;
}

accgyro::SimulationOptions HandHeldSimulation(double lever_arm_m, double outlier_fraction) {
  accgyro::SimulationOptions o;
  o.acc_sigma = 0.02;
  o.gyro_sigma = 0.002;
  o.smooth_turns = true;
  const double q = M_PI / 2.0;
  o.profile.push_back({3.0, -1, 0.0});
  auto turn = [&](int axis, int times) {
    for (int i = 0; i < times; ++i) {
      o.profile.push_back({1.5, axis, q});
      o.profile.push_back({2.0, -1, 0.0});
    }
  };
  turn(0, 4);
  turn(1, 4);
  turn(0, 1);
  turn(2, 4);
  o.gain << 1.02, 0.01, -0.005, 0.0, 0.98, 0.008, 0.0, 0.0, 1.01;
  o.acc_bias = Eigen::Vector3d(0.1, -0.2, 0.15);
  o.gyro_bias = Eigen::Vector3d(0.01, -0.02, 0.015);
  // The lever arm's direction is fixed; its length is the experiment's knob.
  o.lever_arm = lever_arm_m * Eigen::Vector3d(0.6, 0.48, 0.64);
  o.outlier_fraction = outlier_fraction;
  o.outlier_sigma = 2.0;
  return o;
}

SimulatedProblem MakeSimulatedProblem(const accgyro::SimulationOptions& sim,
                                      std::uint64_t seed,
                                      bool known_nuisance,
                                      const accgyro::AccGyroConfig& config) {
  SimulatedProblem p;
  auto log = std::make_shared<Sequence>(accgyro::Simulate(sim, seed, &p.truth));
  p.log = log;
  accgyro::AccGyroConfig c = config;
  c.gravity = sim.gravity;
  p.setup = accgyro::SetUpAccGyro(c, p.log);
  const Eigen::Matrix3d acc_cov =
      Eigen::Matrix3d::Identity() * std::max(sim.acc_sigma * sim.acc_sigma, 1e-12);
  const Eigen::Matrix3d gyro_cov =
      Eigen::Matrix3d::Identity() * std::max(sim.gyro_sigma * sim.gyro_sigma, 1e-14);
  if (known_nuisance) {
    Eigen::VectorXd theta = p.setup.layout.values();
    const Eigen::VectorXd truth =
        accgyro::PackTheta(p.truth.gain, p.truth.acc_bias, p.truth.gyro_bias, acc_cov, gyro_cov);
    theta.segment(accgyro::kGyroBiasOffset, 3) = truth.segment(accgyro::kGyroBiasOffset, 3);
    theta.segment(accgyro::kAccNoiseLogSdOffset, 12) =
        truth.segment(accgyro::kAccNoiseLogSdOffset, 12);
    p.setup.layout.set_values(theta);
    p.setup.filter->acc_noise_cov = acc_cov;
    p.setup.filter->gyro_noise_cov = gyro_cov;
  }
  p.cost = std::make_shared<accgyro::AccGyroCost>(p.setup.filter);
  // The truth's noise covariances are those simulated (isotropic).
  p.theta_true =
      accgyro::PackTheta(p.truth.gain, p.truth.acc_bias, p.truth.gyro_bias, acc_cov, gyro_cov);
  p.theta_true.segment<3>(accgyro::kLeverArmOffset) = sim.lever_arm;
  // The motion noise is not simulated: its block keeps its start value (the
  // term is off unless the block is free).
  p.theta_true[accgyro::kMotionNoiseOffset] = p.setup.layout.values()[accgyro::kMotionNoiseOffset];
  // Nor is the body's acceleration (models/imu/body_motion.h): its blocks too.
  p.theta_true.segment<3>(accgyro::kBodyMotionSdOffset) =
      p.setup.layout.values().segment<3>(accgyro::kBodyMotionSdOffset);
  return p;
}

void AddBodyMotion(const std::vector<char>& moving,
                   const accgyro::SimulatedTruth& truth,
                   double s_h,
                   double s_v,
                   double tau,
                   std::uint64_t seed,
                   Sequence* log) {
  std::mt19937_64 rng(seed + 1000);
  std::normal_distribution<double> n01;
  const Eigen::Vector3d sd(s_h, s_h, s_v);
  Eigen::Vector3d a = Eigen::Vector3d::Zero();  // zero at rest: a move starts from 0
  for (int k = 0; k < log->size(); ++k) {
    if (!moving[k]) {
      a.setZero();
      continue;
    }
    const double phi = std::exp(-(k > 0 ? log->t[k] - log->t[k - 1] : 0.01) / tau);
    for (int i = 0; i < 3; ++i) a[i] = phi * a[i] + sd[i] * std::sqrt(1.0 - phi * phi) * n01(rng);
    log->acc[k] += truth.gain * (truth.orientation[k].toRotationMatrix().transpose() * a);
  }
}

SimulatedProblem PosterProblem(const std::vector<std::string>& free, std::uint64_t seed) {
  accgyro::AccGyroConfig config;
  config.free = free;
  return MakeSimulatedProblem(PosterSimulation(), seed, false, config);
}

std::unique_ptr<Objective> AutoDiff(const SimulatedProblem& p) {
  return std::make_unique<AutoDiffObjective<accgyro::AccGyroCost>>(p.cost, p.setup.layout);
}

std::unique_ptr<Objective> NumericDiff(const SimulatedProblem& p) {
  return std::make_unique<NumericDiffObjective<accgyro::AccGyroCost>>(p.cost, p.setup.layout);
}

Eigen::VectorXd CentralGradient(const std::function<double(const Eigen::VectorXd&)>& f,
                                const Eigen::VectorXd& x,
                                double h) {
  Eigen::VectorXd g(x.size());
  for (int i = 0; i < x.size(); ++i) {
    const double step = h * std::max(1.0, std::abs(x[i]));
    Eigen::VectorXd xp = x, xm = x;
    xp[i] += step;
    xm[i] -= step;
    g[i] = (f(xp) - f(xm)) / (2.0 * step);
  }
  return g;
}

void ExpectGradientMatchesCentralDifferences(const Objective& objective,
                                             const Eigen::VectorXd& x,
                                             const std::vector<std::string>& names) {
  double V;
  Eigen::VectorXd g;
  ASSERT_TRUE(objective.Evaluate(x, &V, &g, nullptr));
  const Eigen::VectorXd fd = CentralGradient(
      [&](const Eigen::VectorXd& xi) {
        double v;
        EXPECT_TRUE(objective.Evaluate(xi, &v, nullptr, nullptr));
        return v;
      },
      x,
      1e-5);
  for (int i = 0; i < x.size(); ++i) {
    EXPECT_LE(std::abs(g[i] - fd[i]), 1e-6 * std::max(1.0, std::abs(g[i])))
        << names[i] << ": autodiff " << g[i] << " vs central " << fd[i];
  }
}

Eigen::MatrixXd FisherAtTruth(const SimulatedProblem& p) {
  double V;
  Eigen::VectorXd g;
  Eigen::MatrixXd F;
  EXPECT_TRUE(AutoDiff(p)->Evaluate(p.setup.layout.FreeValues(p.theta_true), &V, &g, &F));
  return F;
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string MakeTempDir(const std::string& tag) {
  std::string templ =
      (std::filesystem::temp_directory_path() / ("pemcal_" + tag + "_XXXXXX")).string();
  char* made = ::mkdtemp(templ.data());
  return made ? std::string(made) : std::string();
}

std::string SourcePath(const std::string& relative) {
  // CTest runs the tests with the repository root as working directory.
  return relative;
}

}  // namespace testing
}  // namespace pemcal
