// The rest detector finds the rests of a simulated poster-protocol log.
#include <gtest/gtest.h>

#include "framework/stationary.h"
#include "models/accgyro/accgyro_simulator.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

TEST(Stationary, FindsTheRestsOfThePosterProtocol) {
  accgyro::SimulationOptions sim = testing::PosterSimulation();
  sim.acc_sigma = 0.05;
  sim.gyro_sigma = 0.005;
  const Sequence seq = accgyro::Simulate(sim, 3, nullptr);
  const StationaryResult r = DetectStationary(seq, seq.parts[0], StationaryOptions());
  // Profile: rest 1 s, turn 4 s, rest 1 s, turn, rest, turn, rest: 4 rests.
  ASSERT_EQ(r.segments.size(), 4u);
  // Each detected rest lies inside a true rest (a window's half-width of
  // margin is lost at each end, never more than the rest itself).
  const double rest_starts[4] = {0.0, 5.0, 10.0, 15.0};
  for (int i = 0; i < 4; ++i) {
    EXPECT_GE(seq.t[r.segments[i].begin], rest_starts[i] - 1e-9);
    EXPECT_LE(seq.t[r.segments[i].end - 1], rest_starts[i] + 1.0);
    EXPECT_GE(r.segments[i].size(), 50);
  }
  // No turn sample is flagged as rest.
  for (int k = 150; k < 450; ++k) EXPECT_FALSE(r.at_rest[k]) << k;
}

TEST(Stationary, MeanAndCovarianceOfARange) {
  const std::vector<Eigen::Vector3d> v = {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(3, 0, 0)};
  Eigen::Vector3d m;
  Eigen::Matrix3d c;
  MeanAndCovariance(v, {0, 2}, &m, &c);
  EXPECT_DOUBLE_EQ(m.x(), 2.0);
  EXPECT_DOUBLE_EQ(c(0, 0), 2.0);  // unbiased: ((1-2)^2 + (3-2)^2) / 1
}

}  // namespace
}  // namespace pemcal
