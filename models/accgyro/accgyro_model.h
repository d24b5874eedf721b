// The accelerometer + gyroscope model (Olsson, Kok, Halvorsen, Schoen),
// templated on the scalar T.
//
// Frames and conventions (docs/theory.md section 1): b is the body frame, which is
// the gyroscope frame by definition; n is the navigation frame with z up.
// The state is q_nb (Hamilton, scalar first), v_n = R(q_nb) v_b. The error
// state is a 3-vector eta in the navigation frame: q = Exp(eta) (.) q~
// (left deviation), chosen because gravity is fixed in n, so the yaw
// component of eta drops out of the accelerometer Jacobian exactly.
//
// Process: the gyroscope integration of the IMU layer
// (models/imu/gyro_integration.h), y_g = G omega + b_g + v.
// Measurement (quasi-static accelerometer):
//   y_a,t = D R(q_t)^T f + b_a + e_a,t,  f = (0, 0, g) m/s^2,
//   e_a ~ N(0, Sigma_a) [(m/s^2)^2], D (3x3, dimensionless) is the gain /
//   misalignment matrix relative to the gyroscope frame, b_a in m/s^2.
//   H = d y_hat / d eta = D R^T [f]x, whose third column is exactly zero.
// Lever arm (optional, accelerometer.lever_arm): an accelerometer at r (m,
// body frame) from the centre of rotation also feels the acceleration of its
// own circular motion,
//   y_a,t = D (R(q_t)^T f + dw/dt x r + w x (w x r)) + b_a + e_a,t,
// with w = G^-1 (y_g - b_g) from the calibrated gyroscope and dw/dt from
// local slopes of the log (framework/local_slope.h); both are noisy, and
// their noise enters S (accgyro_filter.h, MeasurementNoise). The extra term
// does not depend on the attitude, so H is unchanged.
// Calibrated accelerometer output: D^-1 (y_a - b_a).
#ifndef PEMCAL_MODELS_ACCGYRO_ACCGYRO_MODEL_H_
#define PEMCAL_MODELS_ACCGYRO_ACCGYRO_MODEL_H_

#include <cmath>

#include "framework/eigen_types.h"
#include "framework/rotation.h"
#include "framework/small_linear_algebra.h"
#include "models/imu/gyro_integration.h"

namespace pemcal {
namespace accgyro {

// The process model (gyroscope integration) is the IMU layer's
// (models/imu/gyro_integration.h).
using imu::GyroIntegration;
using imu::Normalized;

/// Measurement model: the accelerometer sees gravity only.
template <typename T>
class GravityMeasurement {
 public:
  using Scalar = T;
  static constexpr int kMeasDim = 3;
  /// The yaw column of H is exactly zero (gravity is fixed in n).
  static constexpr int kJacobianColumns = 2;

  GravityMeasurement(const Mat3<T>& gain, const Vec3<T>& bias, double gravity)
      : gain_(gain), bias_(bias), gravity_(gravity) {}

  Vec3<T> Predict(const Quat<T>& q_nb, Mat3<T>* H) const {
    // With R = R(q_nb) = R_nb and f_n = (0, 0, g):
    //   R_bn f_n = g R.row(2)^T,   R_bn [f_n]x = g [R.row(1)^T, -R.row(0)^T, 0],
    // so y_hat and H need D times the rows of R and nothing else. The
    // products are grouped as D R_bn [f_n]x would be, zeros left out.
    const Mat3<T> R = RotationMatrix<T>(q_nb);
    Vec3<T> f_b;
    for (int k = 0; k < 3; ++k) f_b[k] = R(2, k) * gravity_;
    Vec3<T> y_hat;
    for (int i = 0; i < 3; ++i) {
      (*H)(i, 0) = Dot3(gain_.row(i), R.row(1)) * gravity_;
      (*H)(i, 1) = Dot3(gain_.row(i), R.row(0)) * (-gravity_);
      (*H)(i, 2) = T(0);
      y_hat[i] = Dot3(gain_.row(i), f_b) + bias_[i];
    }
    return y_hat;
  }

 private:
  Mat3<T> gain_;
  Vec3<T> bias_;
  double gravity_;
};

/// a = alpha x r + w x (w x r): the acceleration (m/s^2, body frame) of a
/// point at r from the centre of rotation of a body turning at w (rad/s)
/// with angular acceleration alpha (rad/s^2).
template <typename T>
Vec3<T> LeverArmAcceleration(const Vec3<T>& omega, const Vec3<T>& alpha, const Vec3<T>& r) {
  return Cross3(alpha, r) + Cross3(omega, Cross3(omega, r));
}

/// d (w x (w x r)) / d w = (w . r) I + w r^T - 2 r w^T, for the noise that
/// the gyroscope's rate noise puts into the centripetal term.
template <typename T>
Mat3<T> CentripetalRateJacobian(const Vec3<T>& omega, const Vec3<T>& r) {
  Mat3<T> J;
  const T wr = Dot3(omega, r);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) J(i, j) = omega[i] * r[j] - T(2.0) * r[i] * omega[j];
    J(i, i) += wr;
  }
  return J;
}

/// A measurement model plus an attitude-independent offset of its prediction
/// for one sample (the lever-arm term D a of a turning sample). H is the
/// base model's.
template <typename T, class Base>
class OffsetMeasurement {
 public:
  using Scalar = T;
  static constexpr int kMeasDim = Base::kMeasDim;
  static constexpr int kJacobianColumns = Base::kJacobianColumns;

  /// offset == nullptr: the base model unchanged (bit for bit).
  OffsetMeasurement(const Base& base, const Vec<T, kMeasDim>* offset)
      : base_(base), offset_(offset) {}

  template <class State, class Jacobian>
  Vec<T, kMeasDim> Predict(const State& x, Jacobian* H) const {
    Vec<T, kMeasDim> y = base_.Predict(x, H);
    if (offset_) y += *offset_;
    return y;
  }

 private:
  const Base& base_;
  const Vec<T, kMeasDim>* offset_;
};

}  // namespace accgyro
}  // namespace pemcal

#endif  // PEMCAL_MODELS_ACCGYRO_ACCGYRO_MODEL_H_
