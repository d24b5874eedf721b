// The accgyro simulator's random spread of the noise s.d.
// (simulation.random_truth.acc_noise_log_sigma, gyro_noise_log_sigma).
#include "models/accgyro/accgyro_simulator.h"

#include <gtest/gtest.h>

#include <cmath>

namespace pemcal {
namespace accgyro {
namespace {

SimulationOptions RestOnly() {
  SimulationOptions o;
  o.profile = {{20.0, -1, 0.0}};  // level rest: acc = (0, 0, g) + noise, gyro = noise
  o.acc_sigma = 0.3;
  o.gyro_sigma = 0.1;
  return o;
}

// The spread scales each axis's noise by its own factor and draws from its
// own stream: the noise samples are those of the run without it, times
// sd_i / sigma (to rounding), and the truth's covariance is diag(sd^2).
TEST(AccGyroSimulator, NoiseSpreadScalesEachAxisAndKeepsTheStream) {
  const SimulationOptions plain = RestOnly();
  SimulationOptions spread = plain;
  spread.acc_noise_log_sigma = 0.5;
  spread.gyro_noise_log_sigma = 0.5;
  SimulatedTruth tp, ts;
  const Sequence a = Simulate(plain, 9, &tp);
  const Sequence b = Simulate(spread, 9, &ts);
  EXPECT_EQ(tp.acc_noise_sd, Eigen::Vector3d::Constant(0.3));
  EXPECT_EQ(tp.gyro_noise_sd, Eigen::Vector3d::Constant(0.1));
  EXPECT_NE(ts.acc_noise_sd[0], ts.acc_noise_sd[1]);
  const Eigen::Vector3d g(0.0, 0.0, plain.gravity);
  for (int k = 0; k < a.size(); k += 97) {
    for (int i = 0; i < 3; ++i) {
      // Relative 1e-12: the noise is recovered from g + noise (|g| / 0.3 ~ 33
      // times the rounding of a double).
      const double na = (a.acc[k] - g)[i], nb = (b.acc[k] - g)[i];
      EXPECT_NEAR(nb, na * ts.acc_noise_sd[i] / 0.3, 1e-12 * (1.0 + std::abs(nb)) * 40.0);
      EXPECT_NEAR(b.gyro[k][i], a.gyro[k][i] * ts.gyro_noise_sd[i] / 0.1, 1e-15);
    }
  }
  const std::vector<NamedValue> truth = TruthValues(spread, ts);
  for (const NamedValue& v : truth) {
    if (v.name != "accelerometer.noise_covariance") continue;
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        EXPECT_EQ(v.values[3 * i + j], i == j ? ts.acc_noise_sd[i] * ts.acc_noise_sd[i] : 0.0);
      }
    }
  }
}

// Across seeds, log(sd / sigma) has the configured s.d.: over 400 runs x 3
// axes its sample s.d. is within 4 of its standard errors (0.5 / sqrt(2 x
// 1200) = 0.0102) of 0.5, and its mean within 4 x 0.5 / sqrt(1200).
TEST(AccGyroSimulator, NoiseSpreadHasTheConfiguredLogSd) {
  SimulationOptions o = RestOnly();
  o.profile = {{0.05, -1, 0.0}};
  o.acc_noise_log_sigma = 0.5;
  double sum = 0.0, sum2 = 0.0;
  int n = 0;
  for (std::uint64_t seed = 1; seed <= 400; ++seed) {
    SimulatedTruth t;
    Simulate(o, seed, &t);
    for (int i = 0; i < 3; ++i) {
      const double l = std::log(t.acc_noise_sd[i] / o.acc_sigma);
      sum += l;
      sum2 += l * l;
      ++n;
    }
    EXPECT_EQ(t.gyro_noise_sd, Eigen::Vector3d::Constant(o.gyro_sigma));
  }
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 4.0 * 0.5 / std::sqrt(n));
  EXPECT_NEAR(sd, 0.5, 4.0 * 0.5 / std::sqrt(2.0 * n));
}

}  // namespace
}  // namespace accgyro
}  // namespace pemcal
