// The body-motion states of the IMU layer (models/imu/body_motion.h): the
// measurement Jacobian and the transition against central differences
// through Retract, the sign of the body's acceleration in the accelerometer,
// and the process noise of the Singer model.
#include "models/imu/body_motion.h"

#include <gtest/gtest.h>

#include <cmath>

#include "framework/rotation.h"

namespace pemcal {
namespace {

using imu::BodyMotionParameters;
using imu::BodyMotionProcess;
using imu::MotionGravityMeasurement;
using imu::MotionState;

MotionState<double> SomeState() {
  MotionState<double> x;
  x.q = ExpQuat<double>(Vec3<double>(0.4, -0.7, 1.9));
  x.a = Vec3<double>(1.3, -0.8, 0.6);  // horizontal and vertical parts
  return x;
}

Mat3<double> SomeGain() {
  Mat3<double> D;
  D << 1.05, 0.02, -0.03, 0.01, 0.96, 0.04, -0.02, 0.03, 1.02;
  return D;
}

BodyMotionProcess<double> SomeProcess(double tau = 0.3) {
  const imu::GyroIntegration<double> att(
      Vec3<double>(0.01, -0.02, 0.015), Mat3<double>::Identity(), Mat3<double>::Identity() * 1e-4);
  return BodyMotionProcess<double>(att, BodyMotionParameters<double>{0.7, 0.4, tau});
}

// H = d y_hat(x (+) dx) / d dx at 0, all six columns; a sign error in the
// attitude part ([f + a]x mirrored) or a missing R^T on the acceleration
// part fails by O(1).
TEST(BodyMotion, MeasurementJacobianMatchesCentralDifferences) {
  const MotionGravityMeasurement<double> m(SomeGain(), Vec3<double>(0.1, -0.2, 0.15), 9.81);
  const BodyMotionProcess<double> process = SomeProcess();
  const MotionState<double> x = SomeState();
  Mat<double, 3, 6> H, unused;
  m.Predict(x, &H);
  const double h = 1e-6;
  for (int j = 0; j < 6; ++j) {
    Vec<double, 6> d = Vec<double, 6>::Zero();
    d[j] = h;
    const Vec3<double> fd =
        (m.Predict(process.Retract(x, d), &unused) - m.Predict(process.Retract(x, -d), &unused)) /
        (2.0 * h);
    // Central differences of a smooth function of size ~10: error ~1e-9.
    EXPECT_LT((H.col(j) - fd).norm(), 1e-7) << "column " << j;
  }
  // With a horizontal acceleration the heading matters: the yaw column is not 0.
  EXPECT_GT(H.col(2).norm(), 0.1);
}

// Level and still in yaw, a body accelerating at +1 m/s^2 along the
// navigation x axis reads +1 m/s^2 more on its x axis (the specific force is
// a - g_n): the mirror a -> -a would read -1.
TEST(BodyMotion, AccelerometerReadsTheBodysAcceleration) {
  const Mat3<double> D = SomeGain();
  const Vec3<double> b(0.1, -0.2, 0.15);
  const MotionGravityMeasurement<double> m(D, b, 9.81);
  MotionState<double> x;
  x.a = Vec3<double>(1.0, 0.0, 0.0);
  Mat<double, 3, 6> H;
  const Vec3<double> y = m.Predict(x, &H);
  const Vec3<double> expected = D * Vec3<double>(1.0, 0.0, 9.81) + b;
  EXPECT_LT((y - expected).norm(), 1e-12) << y.transpose();
}

// F against central differences of the propagation, on moving and on rest
// steps: Propagate(x (+) dx) (-) Propagate(x) = F dx to first order, (-) the
// inverse of Retract.
TEST(BodyMotion, TransitionMatchesCentralDifferences) {
  const BodyMotionProcess<double> process = SomeProcess();
  const MotionState<double> x = SomeState();
  for (double moving : {1.0, 0.0}) {
    const Vec<double, 4> u(0.9, -1.4, 0.3, moving);
    Mat<double, 6, 6> F, Q, unused_F, unused_Q;
    const MotionState<double> x1 = process.Propagate(x, u, 0.01, &F, &Q);
    auto minus = [&](const MotionState<double>& a, const MotionState<double>& b) {
      Vec<double, 6> out;
      out.head<3>() = LogQuat(QuatProduct(a.q, b.q.conjugate()));
      out.tail<3>() = a.a - b.a;
      return out;
    };
    const double h = 1e-6;
    for (int j = 0; j < 6; ++j) {
      Vec<double, 6> d = Vec<double, 6>::Zero();
      d[j] = h;
      const MotionState<double> xp =
          process.Propagate(process.Retract(x, d), u, 0.01, &unused_F, &unused_Q);
      const MotionState<double> xm =
          process.Propagate(process.Retract(x, -d), u, 0.01, &unused_F, &unused_Q);
      const Vec<double, 6> fd = (minus(xp, x1) - minus(xm, x1)) / (2.0 * h);
      EXPECT_LT((F.col(j) - fd).norm(), 1e-7) << "moving " << moving << ", column " << j;
    }
    if (moving > 0.5) {
      // a decays by phi = exp(-dt / tau) and gains (1 - phi^2) of its
      // stationary variance: s_h^2 on x, y and s_v^2 on z.
      const double phi = std::exp(-0.01 / 0.3);
      EXPECT_NEAR(F(3, 3), phi, 1e-15);
      EXPECT_NEAR(Q(3, 3), 0.49 * (1.0 - phi * phi), 1e-15);
      EXPECT_NEAR(Q(4, 4), 0.49 * (1.0 - phi * phi), 1e-15);
      EXPECT_NEAR(Q(5, 5), 0.16 * (1.0 - phi * phi), 1e-15);
    } else {
      // Into a rest: a is zero, with no uncertainty.
      EXPECT_EQ(x1.a, Vec3<double>::Zero());
      const Mat3<double> Q_a = Q.bottomRightCorner<3, 3>();
      EXPECT_EQ(Q_a.norm(), 0.0);
    }
  }
}

}  // namespace
}  // namespace pemcal
