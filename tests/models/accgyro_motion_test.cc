// The accgyro model with the body's own acceleration as filter states
// (models/accgyro/accgyro_motion_filter.h, models/imu/body_motion.h): the
// exact gradient against central differences, the model without motion as
// its limit, and estimates at their Cramer-Rao bound on logs whose hand
// moves the sensor as the model says, where the model without the states is
// far off.
#include "models/accgyro/accgyro_motion.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>

#include "apps/pemcal/commands.h"
#include "optimizers/gauss_newton.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

using accgyro::kBodyMotionSdOffset;
using accgyro::kBodyMotionTimeOffset;

const std::vector<std::string> kPlain = {"accelerometer.gain_misalignment", "accelerometer.bias"};
const std::vector<std::string> kMotion = {"accelerometer.gain_misalignment",
                                          "accelerometer.bias",
                                          "motion.acceleration_log_sd",
                                          "motion.log_time_constant"};

accgyro::AccGyroConfig Free(const std::vector<std::string>& free) {
  accgyro::AccGyroConfig c;
  c.free = free;
  return c;
}

// The poster's protocol with smooth turns, started tilted (every turn moves
// gravity in the body frame), MEMS-like noise.
accgyro::SimulationOptions Protocol() {
  accgyro::SimulationOptions o = testing::PosterSimulation();
  o.smooth_turns = true;
  o.initial_rpy_deg = Eigen::Vector3d(20, -30, 0);
  o.acc_sigma = 0.05;
  o.gyro_sigma = 0.002;
  return o;
}

struct MotionTruth {
  double horizontal_sd = 0.5, vertical_sd = 0.3, time_constant = 0.3;
};

// A simulated log plus the body's acceleration of the model (a Singer
// process on the samples that the rest detector calls moving, zero at
// rest), y_a += D R^T a with R the true attitude of each sample.
std::shared_ptr<const Sequence> HandHeldLog(std::uint64_t seed,
                                            const MotionTruth& m,
                                            accgyro::SimulatedTruth* truth) {
  const accgyro::SimulationOptions sim = Protocol();
  auto log = std::make_shared<Sequence>(accgyro::Simulate(sim, seed, truth));
  const accgyro::AccGyroSetup setup = accgyro::SetUpAccGyro(Free(kMotion), log);
  testing::AddBodyMotion(setup.filter->turning,
                         *truth,
                         m.horizontal_sd,
                         m.vertical_sd,
                         m.time_constant,
                         seed,
                         log.get());
  return log;
}

std::unique_ptr<CalibrationProblem> Problem(const std::vector<std::string>& free,
                                            std::shared_ptr<const Sequence> log) {
  return Models().Create("accgyro")->CreateProblem(Free(free), std::move(log));
}

// The exact gradient through the motion states, their noise and the
// attitude, with the gyroscope bias free too, away from the optimum.
TEST(AccGyroMotion, GradientMatchesCentralDifferences) {
  accgyro::SimulatedTruth truth;
  const auto log = HandHeldLog(3, MotionTruth{}, &truth);
  std::vector<std::string> free = kMotion;
  free.push_back("gyroscope.bias");
  const auto problem = Problem(free, log);
  Eigen::VectorXd theta = problem->layout().values();
  theta[kBodyMotionSdOffset] += 0.2;
  theta[kBodyMotionSdOffset + 1] -= 0.3;
  theta[kBodyMotionTimeOffset] += 0.25;
  theta[accgyro::kGainOffset + 1] += 0.01;
  theta[accgyro::kAccBiasOffset + 2] -= 0.05;
  testing::ExpectGradientMatchesCentralDifferences(
      *problem->MakeObjective(DerivativeMethod::kAutoDiff),
      problem->layout().FreeValues(theta),
      problem->layout().FreeEntryNames());
}

// With s_h = s_v -> 0 the states carry nothing and the likelihood is the
// model's without them, sample for sample: an error in the attitude part of
// the motion filter's F, H or initial state shows here.
TEST(AccGyroMotion, VanishingMotionIsTheModelWithoutIt) {
  accgyro::SimulatedTruth truth;
  const auto log = HandHeldLog(4, MotionTruth{}, &truth);
  const auto plain = Problem(kPlain, log);
  const auto motion = Problem(kMotion, log);
  Eigen::VectorXd theta = motion->layout().values();
  theta.segment<2>(kBodyMotionSdOffset).setConstant(std::log(1e-7));
  double v_plain = 0.0, v_motion = 0.0;
  Eigen::VectorXd g;
  ASSERT_TRUE(plain->MakeObjective(DerivativeMethod::kAutoDiff)
                  ->Evaluate(plain->layout().FreeValues(theta), &v_plain, &g, nullptr));
  ASSERT_TRUE(motion->MakeObjective(DerivativeMethod::kAutoDiff)
                  ->Evaluate(motion->layout().FreeValues(theta), &v_motion, &g, nullptr));
  // The states' variance is 1e-14 (m/s^2)^2 against Sigma_a = 2.5e-3: the
  // likelihoods differ by ~1e-11 per sample, 2e-8 over the log.
  EXPECT_NEAR(v_motion, v_plain, 1e-6 * std::abs(v_plain)) << v_plain;
  // And with the motion of the log it is a different likelihood (> 100).
  theta.segment<2>(kBodyMotionSdOffset).setConstant(std::log(0.5));
  ASSERT_TRUE(motion->MakeObjective(DerivativeMethod::kAutoDiff)
                  ->Evaluate(motion->layout().FreeValues(theta), &v_motion, &g, nullptr));
  EXPECT_LT(v_motion, v_plain - 100.0);
}

}  // namespace
}  // namespace pemcal

namespace pemcal {
namespace {

struct RunErrors {
  bool converged = false;
  double nees = 0.0;     ///< e^T P^-1 e of D and b_a (12 entries)
  double d_sq = 0.0;     ///< squared error of D's 9 entries
  double b_sq = 0.0;     ///< of b_a's 3
  double d_bound = 0.0;  ///< the bound's trace over D's entries
  double b_bound = 0.0;
};

RunErrors Fit(const std::vector<std::string>& free,
              std::shared_ptr<const Sequence> log,
              const accgyro::SimulatedTruth& truth) {
  RunErrors r;
  const auto problem = Problem(free, std::move(log));
  const auto objective = problem->MakeObjective(DerivativeMethod::kAutoDiff);
  Eigen::VectorXd x = problem->layout().FreeValues();
  const Summary s = GaussNewtonOptimizer().Minimize(*objective, &x);
  r.converged = s.IsConverged();
  double cost;
  Eigen::VectorXd g;
  Eigen::MatrixXd fisher;
  if (!r.converged || !objective->Evaluate(x, &cost, &g, &fisher)) return r;
  // D and b_a are the first 12 free entries (block order).
  const Eigen::MatrixXd P = fisher.inverse().topLeftCorner(12, 12);
  Eigen::VectorXd e(12);
  for (int i = 0; i < 9; ++i) e[i] = x[i] - truth.gain(i / 3, i % 3);
  e.tail<3>() = x.segment<3>(9) - truth.acc_bias;
  r.nees = e.dot(P.ldlt().solve(e));
  r.d_sq = e.head<9>().squaredNorm();
  r.b_sq = e.tail<3>().squaredNorm();
  r.d_bound = P.topLeftCorner(9, 9).trace();
  r.b_bound = P.bottomRightCorner(3, 3).trace();
  return r;
}

// 100 logs whose hand moves the sensor as the model says (s_h 0.5, s_v 0.3
// m/s^2, tau 0.3 s while it turns). With the motion states the estimates of
// D and b_a are at their bound: the pooled NEES of the 12 entries within the
// chi-square 0.999 band for 1,200 degrees of freedom, [0.87, 1.14] (measured
// 1.083), and the RMSE of each block over the root of its bound's trace
// within 3 / sqrt(2 runs) of 1 (measured 0.945, 0.894). The model without
// them is less accurate (1.23x, 1.25x that bound: 1.30x and 1.40x the
// states' RMSE) and, worse, far too sure of itself: its NEES is 2,792, its
// standard errors 53 times too small.
TEST(AccGyroMotionMonteCarlo, EstimatesAtTheirBoundWhereTheModelWithoutStatesIsFar) {
  const int runs = 100;
  double nees = 0.0, d_sq = 0.0, b_sq = 0.0, d_bound = 0.0, b_bound = 0.0;
  double plain_d_sq = 0.0, plain_b_sq = 0.0, plain_nees = 0.0;
  for (int seed = 1; seed <= runs; ++seed) {
    accgyro::SimulatedTruth truth;
    const auto log = HandHeldLog(seed, MotionTruth{}, &truth);
    const RunErrors m = Fit(kMotion, log, truth);
    ASSERT_TRUE(m.converged) << "seed " << seed;
    nees += m.nees;
    d_sq += m.d_sq;
    b_sq += m.b_sq;
    d_bound += m.d_bound;
    b_bound += m.b_bound;
    const RunErrors p = Fit(kPlain, log, truth);
    plain_d_sq += p.d_sq;
    plain_b_sq += p.b_sq;
    plain_nees += p.nees;
  }
  const double pooled = nees / (12.0 * runs);
  const double d_ratio = std::sqrt(d_sq / d_bound), b_ratio = std::sqrt(b_sq / b_bound);
  const double plain_d = std::sqrt(plain_d_sq / d_bound), plain_b = std::sqrt(plain_b_sq / b_bound);
  std::printf(
      "pooled NEES %.3f; RMSE / bound D %.3f b_a %.3f; without states D %.3f b_a %.3f, NEES "
      "%.1f\n",
      pooled,
      d_ratio,
      b_ratio,
      plain_d,
      plain_b,
      plain_nees / (12.0 * runs));
  EXPECT_GT(pooled, 0.87);
  EXPECT_LT(pooled, 1.14);
  const double band = 3.0 / std::sqrt(2.0 * runs);
  EXPECT_NEAR(d_ratio, 1.0, band);
  EXPECT_NEAR(b_ratio, 1.0, band);
  EXPECT_GT(plain_d, 1.1 * d_ratio);
  EXPECT_GT(plain_b, 1.1 * b_ratio);
  EXPECT_GT(plain_nees / (12.0 * runs), 10.0);
}

}  // namespace
}  // namespace pemcal
