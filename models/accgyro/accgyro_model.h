// The accelerometer + gyroscope model (Olsson, Kok, Halvorsen, Schoen),
// templated on the scalar T.
//
// Frames and conventions (THEORY.md section 1): b is the body frame, which is
// the gyroscope frame by definition; n is the navigation frame with z up.
// The state is q_nb (Hamilton, scalar first), v_n = R(q_nb) v_b. The error
// state is a 3-vector eta in the navigation frame: q = Exp(eta) (.) q~
// (left deviation), chosen because gravity is fixed in n, so the yaw
// component of eta drops out of the accelerometer Jacobian exactly.
//
// Process (gyroscope integration), sampling period dt (s):
//   q_{t+1} = q_t (.) Exp(dt (y_g,t - b_g)),  y_g in rad/s, b_g in rad/s,
//   gyroscope noise v_t ~ N(0, Sigma_g) [(rad/s)^2], which enters the left
//   deviation as F = I, Q = dt^2 R(q_{t+1}) Sigma_g R(q_{t+1})^T.
// Measurement (quasi-static accelerometer):
//   y_a,t = D R(q_t)^T f + b_a + e_a,t,  f = (0, 0, g) m/s^2,
//   e_a ~ N(0, Sigma_a) [(m/s^2)^2], D (3x3, dimensionless) is the gain /
//   misalignment matrix relative to the gyroscope frame, b_a in m/s^2.
//   H = d y_hat / d eta = D R^T [f]x, whose third column is exactly zero.
// Calibrated accelerometer output: D^-1 (y_a - b_a).
#ifndef PEMCAL_MODELS_ACCGYRO_ACCGYRO_MODEL_H_
#define PEMCAL_MODELS_ACCGYRO_ACCGYRO_MODEL_H_

#include <cmath>

#include "framework/eigen_types.h"
#include "framework/rotation.h"

namespace pemcal {
namespace accgyro {

/// q / |q|, written out so that Jets take the ADL sqrt.
template <typename T>
Quat<T> Normalized(const Quat<T>& q) {
  using std::sqrt;
  const T n = sqrt(q.coeffs().squaredNorm());
  return Quat<T>(q.w() / n, q.x() / n, q.y() / n, q.z() / n);
}

/// Process model: attitude driven by the bias-corrected gyroscope.
template <typename T>
class GyroIntegration {
 public:
  using Scalar = T;
  using State = Quat<T>;
  static constexpr int kTangentDim = 3;
  static constexpr int kInputDim = 3;

  GyroIntegration(const Vec3<T>& gyro_bias, const Mat3<T>& gyro_noise_cov)
      : gyro_bias_(gyro_bias), gyro_noise_cov_(gyro_noise_cov) {}

  State Propagate(const State& q, const Vec3<double>& y_gyro, double dt, Mat3<T>* F,
                  Mat3<T>* Q) const {
    const Vec3<T> omega = y_gyro.cast<T>() - gyro_bias_;
    const State q_next = Normalized<T>(q * ExpQuat<T>(omega * T(dt)));
    const Mat3<T> R = q_next.toRotationMatrix();
    F->setIdentity();
    *Q = (T(dt * dt) * R) * gyro_noise_cov_ * R.transpose();
    return q_next;
  }

  /// Exp(dx) (.) q: the left (navigation-frame) deviation.
  State Retract(const State& q, const Vec3<T>& dx) const {
    return Normalized<T>(ExpQuat<T>(dx) * q);
  }

 private:
  Vec3<T> gyro_bias_;
  Mat3<T> gyro_noise_cov_;
};

/// Measurement model: the accelerometer sees gravity only.
template <typename T>
class GravityMeasurement {
 public:
  using Scalar = T;
  static constexpr int kMeasDim = 3;

  GravityMeasurement(const Mat3<T>& gain, const Vec3<T>& bias, double gravity)
      : gain_(gain), bias_(bias), gravity_(gravity) {}

  Vec3<T> Predict(const Quat<T>& q_nb, Mat3<T>* H) const {
    const Mat3<T> R_bn = q_nb.toRotationMatrix().transpose();
    const Vec3<T> f_n(T(0), T(0), T(gravity_));
    const Vec3<T> f_b = R_bn * f_n;
    *H = gain_ * R_bn * Skew<T>(f_n);
    return gain_ * f_b + bias_;
  }

 private:
  Mat3<T> gain_;
  Vec3<T> bias_;
  double gravity_;
};

}  // namespace accgyro
}  // namespace pemcal

#endif  // PEMCAL_MODELS_ACCGYRO_ACCGYRO_MODEL_H_
