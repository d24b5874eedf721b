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
// Process (gyroscope integration), sampling period dt (s), with the
// gyroscope model y_g = G omega + b_g + v (G = I in the poster's model):
//   q_{t+1} = q_t (.) Exp(dt G^-1 (y_g,t - b_g)),  y_g, b_g in rad/s,
//   gyroscope noise v_t ~ N(0, Sigma_g) [(rad/s)^2], which enters the left
//   deviation as F = I, Q = dt^2 R(q_{t+1}) G^-1 Sigma_g G^-T R(q_{t+1})^T.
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
  /// F = I for the left deviation (see the header comment).
  static constexpr bool kIdentityTransition = true;
  /// dt = 0: Exp(0) is the identity and Q = 0, so the attitude is held.
  static constexpr bool kHoldsAtZeroPeriod = true;

  /// gain_inverse is G^-1 of y_g = G omega + b_g + v (the identity for the
  /// poster's model); gyro_noise_cov is Sigma_g of v.
  GyroIntegration(const Vec3<T>& gyro_bias, const Mat3<T>& gain_inverse,
                  const Mat3<T>& gyro_noise_cov)
      : gyro_bias_(gyro_bias),
        gain_inverse_(gain_inverse),
        gyro_noise_cov_(gain_inverse * gyro_noise_cov * gain_inverse.transpose()),
        bias_value_(ValuesOf(gyro_bias)),
        gain_inverse_value_(ValuesOf(gain_inverse)),
        noise_value_(ValuesOf(gyro_noise_cov_)),
        bias_is_constant_(LanesAllZero(gyro_bias) && LanesAllZero(gain_inverse)),
        noise_is_constant_(LanesAllZero(gyro_noise_cov_)) {}

  State Propagate(const State& q, const Vec3<double>& y_gyro, double dt, Mat3<T>* F,
                  Mat3<T>* Q) const {
    State q_next;
    if (bias_is_constant_) {
      // b_g is not differentiated (fixed, or plain double): the increment
      // Exp(dt (y_g - b_g)) is a constant, computed in double and applied
      // with Jet-by-double products.
      const Vec3<double> phi = gain_inverse_value_ * (y_gyro - bias_value_) * dt;
      q_next = Normalized<T>(QuatProduct(q, ExpQuat<double>(phi)));
    } else {
      const Vec3<T> omega = gain_inverse_ * (y_gyro.cast<T>() - gyro_bias_);
      q_next = Normalized<T>(QuatProduct(q, ExpQuat<T>(omega * dt)));
    }
    const Mat3<T> R = RotationMatrix<T>(q_next);
    F->setIdentity();
    if (noise_is_constant_) {
      // Q = R (dt^2 Sigma_g) R^T: R Sigma by Jet-by-double products, then
      // only the lower triangle of the symmetric result.
      const Mat3<double> sigma = (dt * dt) * noise_value_;
      Mat3<T> RS;
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) RS(i, j) = Dot3(R.row(i), sigma.col(j));
      }
      for (int j = 0; j < 3; ++j) {
        for (int i = j; i < 3; ++i) {
          (*Q)(i, j) = Dot3(RS.row(i), R.row(j));
          (*Q)(j, i) = (*Q)(i, j);
        }
      }
    } else {
      *Q = (T(dt * dt) * R) * gyro_noise_cov_ * R.transpose();
    }
    return q_next;
  }

  /// Exp(dx) (.) q: the left (navigation-frame) deviation.
  State Retract(const State& q, const Vec3<T>& dx) const {
    return Normalized<T>(QuatProduct(ExpQuat<T>(dx), q));
  }

 private:
  Vec3<T> gyro_bias_;
  Mat3<T> gain_inverse_;
  Mat3<T> gyro_noise_cov_;  ///< covariance of the rate error G^-1 v
  Vec3<double> bias_value_;
  Mat3<double> gain_inverse_value_;
  Mat3<double> noise_value_;
  bool bias_is_constant_;
  bool noise_is_constant_;
};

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
