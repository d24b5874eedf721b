// The accgyro plugin through the conformance battery (conformance.h), for
// the accelerometer blocks alone and jointly with the gyroscope bias and
// gain, on the poster's protocol started tilted (from level the z turn
// keeps gravity on z and carries no information on the x-y entries).
#include <gtest/gtest.h>

#include <string>

#include "tests/conformance/conformance.h"

namespace pemcal {
namespace testing {
namespace {

const char* kJointFree =
    "[accelerometer.gain_misalignment, accelerometer.bias, gyroscope.bias, "
    "gyroscope.gain_misalignment]";

// An experiment with `free` free, sensor noise s.d. `acc` (m/s^2) and `gyro`
// (rad/s), and `extra` lines in the model section. The gyroscope's gain is
// the identity unless it is free (a fixed block is held at its truth).
std::string Experiment(const std::string& free,
                       double acc,
                       double gyro,
                       const std::string& extra = "") {
  const std::string gyro_gain =
      free == kJointFree ? "[[1.02, 0.01, -0.02], [0.015, 0.98, 0.01], [-0.01, 0.02, 1.01]]"
                         : "[[1, 0, 0], [0, 1, 0], [0, 0, 1]]";
  return "model:\n"
         "  name: accgyro\n"
         "  free: " +
         free + "\n" + extra +
         "simulation:\n"
         "  sample_rate_hz: 100\n"
         "  initial_orientation_deg: [20, -30, 0]\n"
         "  profile:\n"
         "    - {rest: 2.0}\n"
         "    - {turn: x, angle_deg: 360, duration: 4.0}\n"
         "    - {rest: 1.0}\n"
         "    - {turn: y, angle_deg: 360, duration: 4.0}\n"
         "    - {rest: 1.0}\n"
         "    - {turn: z, angle_deg: 360, duration: 4.0}\n"
         "    - {rest: 1.0}\n"
         "  noise: {accelerometer_sigma: " +
         std::to_string(acc) + ", gyroscope_sigma: " + std::to_string(gyro) +
         "}\n"
         "  truth:\n"
         "    accelerometer:\n"
         "      gain_misalignment: [[1.05, 0.02, -0.03], [0.0, 0.96, 0.04], [0.0, 0.0, 1.02]]\n"
         "      bias: [0.1, -0.2, 0.15]\n"
         "    gyroscope:\n"
         "      bias: [0.01, -0.02, 0.015]\n"
         "      gain_misalignment: " +
         gyro_gain +
         "\n"
         "optimizer:\n"
         "  name: gauss_newton\n"
         "  max_iterations: 100\n";
}

const char* kAccFree = "[accelerometer.gain_misalignment, accelerometer.bias]";

ConformanceCase AccelerometerCase() {
  ConformanceCase c;
  c.name = "accgyro_acc";
  // Noise of a consumer MEMS unit on the accelerometer, a quiet gyroscope:
  // the rest estimate of b_g then moves D by far less than its bound.
  c.experiment_yaml = Experiment(kAccFree, 0.05, 0.002);
  c.noise_free_yaml = Experiment(kAccFree, 0.0, 0.0);
  c.compared_blocks = {"accelerometer.gain_misalignment", "accelerometer.bias"};
  c.bad_configs = {
      {Experiment("[accelerometer.gain, accelerometer.bias]", 0.05, 0.002),
       "unknown parameter block 'accelerometer.gain'"},
      {Experiment(kAccFree, 0.05, 0.002, "  stationary: {window_s: -1}\n"), "window_s"},
      {Experiment(kAccFree, 0.05, 0.002, "  robust: {loss: cauchy}\n"), "loss"},
      {Experiment(kAccFree, 0.05, 0.002, "  select: {level: 0.99}\n"), "select"},
      {Experiment(kJointFree,
                  0.05,
                  0.002,
                  "  initial: {accelerometer: {gain_misalignment: "
                  "[[1, 0, 0], [0.1, 1, 0], [0, 0, 1]]}}\n"),
       "upper triangular"},
  };
  return c;
}

ConformanceCase JointCase() {
  ConformanceCase c = AccelerometerCase();
  c.name = "accgyro_joint";
  c.experiment_yaml = Experiment(kJointFree, 0.05, 0.002);
  c.noise_free_yaml = Experiment(kJointFree, 0.0, 0.0);
  c.compared_blocks = {"accelerometer.gain_misalignment",
                       "accelerometer.bias",
                       "gyroscope.bias",
                       "gyroscope.gain_misalignment"};
  return c;
}

TEST(AccGyroConformance, GradientMatchesCentralDifferences) {
  ExpectGradientMatchesCentralDifferences(AccelerometerCase(), 0.01);
  ExpectGradientMatchesCentralDifferences(JointCase(), 0.003);
}

TEST(AccGyroConformance, NoiseFreeLogIsRecovered) {
  ExpectNoiseFreeRecovery(AccelerometerCase());
  ExpectNoiseFreeRecovery(JointCase());
}

// Slacks 1.3 on each entry's chi-square interval and kPooledSlack (1.06) on
// the pooled NEES's: the bound treats the rest estimates of b_g, Sigma_a and
// Sigma_g as known (docs/theory.md section 5.3). Measured at 200 runs: NEES
// / dof 1.033 (accepted [0.861, 1.157]) and 1.031 ([0.881, 1.133]).
TEST(AccGyroConformance, MonteCarloSpreadMatchesTheFisherBound) {
  ExpectSpreadMatchesFisher(AccelerometerCase(), 1.3, kPooledSlack);
}

TEST(AccGyroConformance, JointMonteCarloSpreadMatchesTheFisherBound) {
  ExpectSpreadMatchesFisher(JointCase(), 1.3, kPooledSlack);
}

TEST(AccGyroConformance, BadConfigsAreRefused) { ExpectBadConfigsRefused(AccelerometerCase()); }

}  // namespace
}  // namespace testing
}  // namespace pemcal
