// The magnetometer model with the body's own acceleration as filter states
// (models/magnetometer/magnetometer_motion_filter.h): the exact gradient
// against central differences, and the model without motion as its limit,
// in the likelihood and in the filtered and smoothed attitude (yaw from the
// field).
#include "models/magnetometer/magnetometer_motion.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "apps/pemcal/commands.h"
#include "framework/config.h"
#include "models/magnetometer/magnetometer_plugin.h"
#include "models/magnetometer/magnetometer_simulator.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace magnetometer {
namespace {

using accgyro::kBodyMotionSdOffset;
using accgyro::kBodyMotionTimeOffset;

const char* const kPlain = "name: magnetometer\n";
const char* const kMotion =
    "name: magnetometer\n"
    "free: [accelerometer.gain_misalignment, accelerometer.bias, magnetometer.gain_misalignment,\n"
    "       magnetometer.bias, magnetometer.dip_angle, motion.acceleration_log_sd,\n"
    "       motion.log_time_constant]\n";

// The poster's protocol with smooth turns, started tilted, MEMS-like noise,
// and a magnetometer with soft and hard iron.
MagSimulationOptions Protocol() {
  MagSimulationOptions o;
  o.inertial = testing::PosterSimulation();
  o.inertial.smooth_turns = true;
  o.inertial.initial_rpy_deg = Eigen::Vector3d(20, -30, 40);
  o.inertial.acc_sigma = 0.05;
  o.inertial.gyro_sigma = 0.002;
  o.gain << 28.0, 1.5, -0.8, 0.6, 25.5, 1.1, -1.2, 0.4, 27.0;
  o.bias = Eigen::Vector3d(3.0, -5.0, 2.0);
  o.sigma = 0.1;
  return o;
}

// A simulated log whose accelerometer also sees a hand's acceleration of the
// model (a Singer process, s_h 0.5, s_v 0.3 m/s^2, tau 0.3 s, on the samples
// the rest detector calls moving, zero at rest): y_a += D R^T a.
std::shared_ptr<const Sequence> HandHeldLog(std::uint64_t seed) {
  accgyro::SimulatedTruth truth;
  MagTruth mag_truth;
  auto log = std::make_shared<Sequence>(SimulateMagnetometer(Protocol(), seed, &truth, &mag_truth));
  const MagSetup setup =
      SetUpMagnetometer(ParseMagConfig(ConfigNode::LoadString(kMotion, "test")), log);
  testing::AddBodyMotion(setup.filter->inertial->turning, truth, 0.5, 0.3, 0.3, seed, log.get());
  return log;
}

std::unique_ptr<CalibrationProblem> Problem(const char* yaml, std::shared_ptr<const Sequence> log) {
  const auto plugin = Models().Create("magnetometer");
  const auto config = plugin->ParseCalibration(ConfigNode::LoadString(yaml, "test"));
  return plugin->CreateProblem(*config, std::move(log));
}

// The exact gradient through the motion states, their noise, the attitude
// and the magnetometer channel, with the gyroscope bias free too, away from
// the optimum (with tau's derivative dropped in the definition: autodiff 0
// against central -1,289 on motion.log_time_constant).
TEST(MagnetometerMotion, GradientMatchesCentralDifferences) {
  const auto log = HandHeldLog(3);
  const char* const with_gyro =
      "name: magnetometer\n"
      "free: [accelerometer.gain_misalignment, accelerometer.bias, gyroscope.bias,\n"
      "       magnetometer.gain_misalignment, magnetometer.bias, magnetometer.dip_angle,\n"
      "       motion.acceleration_log_sd, motion.log_time_constant]\n";
  const auto problem = Problem(with_gyro, log);
  Eigen::VectorXd theta = problem->layout().values();
  theta[kBodyMotionSdOffset] += 0.2;
  theta[kBodyMotionSdOffset + 1] -= 0.3;
  theta[kBodyMotionTimeOffset] += 0.25;
  theta[accgyro::kGainOffset + 1] += 0.01;
  theta[accgyro::kAccBiasOffset + 2] -= 0.05;
  theta[kMagBiasOffset] += 0.5;
  theta[kDipOffset] += 0.02;
  testing::ExpectGradientMatchesCentralDifferences(
      *problem->MakeObjective(DerivativeMethod::kAutoDiff),
      problem->layout().FreeValues(theta),
      problem->layout().FreeEntryNames());
}

// With s_h = s_v -> 0 the states carry nothing and the likelihood is the
// model's without them: an error in the attitude part of the motion
// filter's F, H (either channel) or initial state (its yaw) shows here.
TEST(MagnetometerMotion, VanishingMotionIsTheModelWithoutIt) {
  const auto log = HandHeldLog(4);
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
  // The states' variance is 1e-14 (m/s^2)^2 against Sigma_a ~ 2.5e-3:
  // measured 5e-6 apart (2.5e-11 relative) of V = 196,362; the field's H at
  // half its value puts them 1,699 apart.
  std::printf("V without motion %.6f, with vanishing motion %.6f\n", v_plain, v_motion);
  EXPECT_NEAR(v_motion, v_plain, 1e-6 * std::abs(v_plain)) << v_plain;
  // Both channels are there: the magnetometer's innovations too.
  const std::vector<Diagnostics> channels = motion->DiagnoseChannels(theta);
  ASSERT_EQ(channels.size(), 2u);
  EXPECT_EQ(channels[1].channel, "magnetometer");
  EXPECT_EQ(channels[1].samples, plain->DiagnoseChannels(theta)[1].samples);
  // And with the motion of the log it is a different likelihood (measured
  // 203,875 lower).
  theta.segment<2>(kBodyMotionSdOffset).setConstant(std::log(0.5));
  ASSERT_TRUE(motion->MakeObjective(DerivativeMethod::kAutoDiff)
                  ->Evaluate(motion->layout().FreeValues(theta), &v_motion, &g, nullptr));
  std::printf("with s = 0.5 m/s^2: %.6f\n", v_motion);
  EXPECT_LT(v_motion, v_plain - 100.0);
}

// The filtered attitude of the motion filter, with vanishing motion, is the
// model's without it, heading included (the yaw start from the field),
// and so is the smoothed one.
TEST(MagnetometerMotion, AttitudeWithVanishingMotionIsTheModelsWithoutIt) {
  const auto log = HandHeldLog(5);
  const auto plain = Problem(kPlain, log);
  const auto motion = Problem(kMotion, log);
  Eigen::VectorXd theta = motion->layout().values();
  theta.segment<2>(kBodyMotionSdOffset).setConstant(std::log(1e-7));
  std::vector<AttitudeSample> a_plain, a_motion;
  ASSERT_TRUE(plain->Attitude(theta, AttitudeEstimate::kFiltered, &a_plain));
  ASSERT_TRUE(motion->Attitude(theta, AttitudeEstimate::kFiltered, &a_motion));
  ASSERT_EQ(a_motion.size(), a_plain.size());
  double worst = 0.0;
  for (std::size_t k = 0; k < a_plain.size(); ++k) {
    worst = std::max(worst, a_motion[k].q.angularDistance(a_plain[k].q));
  }
  // Measured 6e-12 rad at most: the same filter to the states' 1e-14
  // variance. Broken, it is far above 1e-6: the yaw start of the inertial
  // model alone (without the field's) 0.030 rad, the field's H at half its
  // value 0.014 rad.
  std::printf("largest attitude difference, vanishing motion: %.3g rad\n", worst);
  EXPECT_LT(worst, 1e-6);
  // With the log's motion (s 0.5 m/s^2) it is the motion filter's own:
  // measured 0.050 rad from the model's without it (0 when the plugin hands
  // out the filter without the states).
  theta.segment<2>(kBodyMotionSdOffset).setConstant(std::log(0.5));
  ASSERT_TRUE(motion->Attitude(theta, AttitudeEstimate::kFiltered, &a_motion));
  double moved = 0.0;
  for (std::size_t k = 0; k < a_plain.size(); ++k) {
    moved = std::max(moved, a_motion[k].q.angularDistance(a_plain[k].q));
  }
  std::printf("largest attitude difference, s = 0.5 m/s^2: %.3g rad\n", moved);
  EXPECT_GT(moved, 1e-3);
  // The smoothed one over the 6-dim state (models/imu/motion_smoother.h),
  // with vanishing motion, is the 3-state smoother's: measured 2.5e-12 rad
  // at most (0.037 rad when the plugin hands out the filtered one instead).
  theta.segment<2>(kBodyMotionSdOffset).setConstant(std::log(1e-7));
  ASSERT_TRUE(plain->Attitude(theta, AttitudeEstimate::kSmoothed, &a_plain));
  ASSERT_TRUE(motion->Attitude(theta, AttitudeEstimate::kSmoothed, &a_motion));
  double smoothed = 0.0;
  for (std::size_t k = 0; k < a_plain.size(); ++k) {
    smoothed = std::max(smoothed, a_motion[k].q.angularDistance(a_plain[k].q));
  }
  std::printf("largest smoothed attitude difference, vanishing motion: %.3g rad\n", smoothed);
  EXPECT_LT(smoothed, 1e-6);
}

}  // namespace
}  // namespace magnetometer
}  // namespace pemcal
