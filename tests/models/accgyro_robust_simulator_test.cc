// The robust weights' formulas and the simulator's hand-held features that
// the robust estimation is tested on (tests/models/accgyro_robust_test.cc):
// the lever arm's centripetal and tangential accelerations, smooth turns and
// outliers.
#include <gtest/gtest.h>

#include <cmath>

#include "framework/robust.h"
#include "models/accgyro/accgyro_simulator.h"

namespace pemcal {
namespace {

using accgyro::SimulationOptions;

TEST(RobustWeight, FormulasAndTheirLimits) {
  RobustOptions t;
  t.loss = RobustLoss::kStudentT;
  t.dof = 4.0;
  EXPECT_DOUBLE_EQ(RobustWeight(t, 3.0, 3), 1.0);              // d2 = m: weight 1
  EXPECT_DOUBLE_EQ(RobustWeight(t, 0.0, 3), 7.0 / 4.0);        // more peaked than N
  EXPECT_NEAR(RobustWeight(t, 100.0, 3), 7.0 / 104.0, 1e-15);  // a 10-sigma spike
  RobustOptions h;
  h.loss = RobustLoss::kHuber;
  h.huber_threshold = 3.0;
  EXPECT_DOUBLE_EQ(RobustWeight(h, 8.99, 3), 1.0);
  EXPECT_NEAR(RobustWeight(h, 36.0, 3), 0.5, 1e-15);             // d = 6 = 2c
  EXPECT_DOUBLE_EQ(RobustWeight(RobustOptions{}, 1e6, 3), 1.0);  // gaussian
  // Student-t tends to the Gaussian as nu grows.
  t.dof = 1e9;
  EXPECT_NEAR(RobustWeight(t, 50.0, 3), 1.0, 1e-6);
}

SimulationOptions Quiet() {
  SimulationOptions o;
  o.acc_sigma = 0.0;
  o.gyro_sigma = 0.0;
  return o;
}

// The centripetal acceleration points from the sensor to the centre of
// rotation: with r along +y and a turn about z, the sensor reads -w^2 r on y.
// A sign error (or omega x r x omega) would read +w^2 r.
TEST(RobustSimulator, LeverArmAddsCentripetalAccelerationTowardsTheCentre) {
  SimulationOptions o = Quiet();
  o.profile = {{1.0, -1, 0.0}, {2.0, 2, M_PI}};  // half a turn about z in 2 s
  o.lever_arm = Eigen::Vector3d(0.0, 0.1, 0.0);
  const Sequence s = accgyro::Simulate(o, 1, nullptr);
  const double w = M_PI / 2.0;
  const int k = 150;  // inside the turn
  EXPECT_NEAR(s.acc[k].y(), -w * w * 0.1, 1e-12);
  EXPECT_NEAR(s.acc[k].x(), 0.0, 1e-12);  // constant rate: no tangential part
  EXPECT_NEAR(s.acc[k].z(), o.gravity, 1e-12);
  EXPECT_NEAR(s.acc[50].y(), 0.0, 1e-15);  // at rest
}

// A smooth turn ends at its angle and has angular acceleration alpha: the
// tangential term alpha x r. After a smooth +90 deg turn about x from level,
// gravity in the body frame is f_b = R^T (0,0,g) = (0, g, 0).
TEST(RobustSimulator, SmoothTurnEndsAtItsAngleWithTangentialAcceleration) {
  SimulationOptions o = Quiet();
  o.smooth_turns = true;
  o.profile = {{0.5, -1, 0.0}, {1.0, 0, M_PI / 2.0}, {0.5, -1, 0.0}};
  o.lever_arm = Eigen::Vector3d(0.0, 0.0, 0.2);
  const Sequence s = accgyro::Simulate(o, 1, nullptr);
  const Eigen::Vector3d last = s.acc.back();
  EXPECT_NEAR(last.x(), 0.0, 1e-9);
  EXPECT_NEAR(last.y(), o.gravity, 1e-9);
  EXPECT_NEAR(last.z(), 0.0, 1e-9);
  // At a quarter of the turn the rate is (A/T)(1 - cos(pi/2)) = A/T and
  // alpha = (A/T)(2 pi/T): tangential alpha x r with r = 0.2 z, about x is
  // (alpha, 0, 0) x (0, 0, 0.2) = (0, -0.2 alpha, 0) on top of gravity and
  // the centripetal -w^2 r along z.
  const int k = 50 + 25;
  const double A = M_PI / 2.0, T = 1.0, w = A / T, alpha = A / T * 2.0 * M_PI / T;
  SimulationOptions no_arm = o;
  no_arm.lever_arm.setZero();
  const Sequence s0 = accgyro::Simulate(no_arm, 1, nullptr);
  const Eigen::Vector3d dyn = s.acc[k] - s0.acc[k];
  EXPECT_NEAR(dyn.y(), -0.2 * alpha, 1e-9);
  EXPECT_NEAR(dyn.z(), -w * w * 0.2, 1e-9);
  EXPECT_NEAR(dyn.x(), 0.0, 1e-12);
}

TEST(RobustSimulator, OutliersHitTheirShareOfSamplesAndNothingElse) {
  SimulationOptions o;  // noisy: outliers must not shift the other samples
  o.profile = SimulationOptions::PosterProfile();
  SimulationOptions dirty = o;
  dirty.outlier_fraction = 0.05;
  dirty.outlier_sigma = 5.0;
  const Sequence a = accgyro::Simulate(o, 7, nullptr), b = accgyro::Simulate(dirty, 7, nullptr);
  ASSERT_EQ(a.size(), b.size());
  int hit = 0;
  for (int k = 0; k < a.size(); ++k) {
    hit += (a.acc[k] - b.acc[k]).norm() > 0.0;
    EXPECT_EQ(a.gyro[k], b.gyro[k]);
  }
  // Binomial(n, 0.05): mean 0.05 n, s.d. sqrt(0.0475 n); 4 s.d. either way.
  const double n = a.size(), sd = std::sqrt(0.0475 * n);
  EXPECT_NEAR(hit, 0.05 * n, 4.0 * sd);
}

}  // namespace
}  // namespace pemcal
