// The magnetometer plugin through the conformance battery (conformance.h):
// the accelerometer's D, b_a and the magnetometer's D_m, o_m and dip,
// jointly in one filter, on turns about every body axis from two attitudes
// (the field and gravity seen in many directions), the magnetometer at half
// the log's rate holding its value in between.
#include <gtest/gtest.h>

#include <string>

#include "tests/conformance/conformance.h"

namespace pemcal {
namespace testing {
namespace {

const char* kFree =
    "[accelerometer.gain_misalignment, accelerometer.bias, magnetometer.gain_misalignment, "
    "magnetometer.bias, magnetometer.dip_angle]";

std::string Experiment(double acc,
                       double gyro,
                       double mag,
                       const std::string& extra = "",
                       const std::string& free = kFree) {
  return "model:\n"
         "  name: magnetometer\n"
         "  free: " +
         free + "\n" + extra +
         "simulation:\n"
         "  sample_rate_hz: 100\n"
         "  initial_orientation_deg: [20, -30, 40]\n"
         "  profile:\n"
         "    - {rest: 2.0}\n"
         "    - {turn: x, angle_deg: 360, duration: 4.0}\n"
         "    - {rest: 1.0}\n"
         "    - {turn: y, angle_deg: 360, duration: 4.0}\n"
         "    - {rest: 1.0}\n"
         "    - {turn: z, angle_deg: 360, duration: 4.0}\n"
         "    - {rest: 1.0}\n"
         "    - {turn: x, angle_deg: 90, duration: 1.5}\n"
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
         "      gain_misalignment: [[1.02, 0.01, -0.02], [0.0, 0.98, 0.015], [0.0, 0.0, 1.01]]\n"
         "      bias: [0.1, -0.2, 0.15]\n"
         "    gyroscope: {bias: [0.01, -0.02, 0.015]}\n"
         "  magnetometer:\n"
         "    gain_misalignment: [[28.0, 1.5, -0.8], [0.6, 25.5, 1.1], [-1.2, 0.4, 27.0]]\n"
         "    bias: [3.0, -5.0, 2.0]\n"
         "    dip_angle_deg: -68.0\n"
         "    sigma: " +
         std::to_string(mag) +
         "\n"
         "    hold_samples: 2\n"
         "optimizer:\n"
         "  name: gauss_newton\n"
         "  max_iterations: 100\n";
}

ConformanceCase MagnetometerCase() {
  ConformanceCase c;
  c.name = "magnetometer";
  c.experiment_yaml = Experiment(0.05, 0.002, 0.2);
  // Every entry to 1e-8 of its block's scale (measured: D_m, 28 uT, within
  // 6.5e-8 uT, 2.3e-9 of it; the accelerometer's blocks within 6e-12).
  c.noise_free_yaml = Experiment(0.0, 0.0, 0.0);
  c.noise_free_tolerance = 1e-8;
  c.compared_blocks = {"accelerometer.gain_misalignment",
                       "accelerometer.bias",
                       "magnetometer.gain_misalignment",
                       "magnetometer.bias",
                       "magnetometer.dip_angle"};
  c.bad_configs = {
      {Experiment(0.05, 0.002, 0.2, "", "[magnetometer.gain, magnetometer.bias]"),
       "unknown parameter block 'magnetometer.gain'"},
      {Experiment(0.05, 0.002, 0.2, "", "auto"), "'auto' is not available"},
      {Experiment(0.05, 0.002, 0.2, "  initial: {magnetometer: {bias: [0, 0, 0]}}\n"),
       "give all three"},
      {Experiment(0.05, 0.002, 0.2, "  magnetometer: {repeats_are_held: maybe}\n"),
       "repeats_are_held"},
  };
  return c;
}

// Offset 0.03 (accgyro's tests use 0.01 and 0.003): the cost of this log is
// about 5e4 and its round-off about 1e-9, so a central difference with the
// step 1e-5 max(1, |x|) carries ~1e-4 of noise; near the optimum some
// entries' gradients are then too small (|g| ~ 3-10, measured) for the
// 1e-6 relative tolerance. Farther out the gradients are larger.
TEST(MagnetometerConformance, GradientMatchesCentralDifferences) {
  ExpectGradientMatchesCentralDifferences(MagnetometerCase(), 0.03);
}

TEST(MagnetometerConformance, NoiseFreeLogIsRecovered) {
  ExpectNoiseFreeRecovery(MagnetometerCase());
}

// Slacks as for accgyro: the bound treats the rest estimates of b_g and the
// noise covariances as known. Measured at 200 runs: NEES / dof 1.041
// (accepted [0.886, 1.127]).
TEST(MagnetometerConformance, MonteCarloSpreadMatchesTheFisherBound) {
  ExpectSpreadMatchesFisher(MagnetometerCase(), 1.3, kPooledSlack);
}

TEST(MagnetometerConformance, BadConfigsAreRefused) { ExpectBadConfigsRefused(MagnetometerCase()); }

}  // namespace
}  // namespace testing
}  // namespace pemcal
