// The attitude process model shared by the IMU plugins: the attitude q_nb
// driven by the bias- and gain-corrected gyroscope, templated on the scalar
// T (framework/ekf.h, ProcessModel concept).
//
// Frames and conventions (docs/theory.md section 1): b is the body frame,
// which is the gyroscope frame by definition; n is the navigation frame with
// z up; q_nb is Hamilton, scalar first, v_n = R(q_nb) v_b. The error state is
// a 3-vector eta in the navigation frame: q = Exp(eta) (.) q~ (left
// deviation).
//
// With the gyroscope model y_g = G omega + b_g + v (y_g, b_g in rad/s, G
// dimensionless, v ~ N(0, Sigma_g) in (rad/s)^2) and sampling period dt (s):
//   q_{t+1} = q_t (.) Exp(dt G^-1 (y_g,t - b_g)),
//   F = I,  Q = dt^2 R(q_{t+1}) G^-1 Sigma_g G^-T R(q_{t+1})^T.
#ifndef PEMCAL_MODELS_IMU_GYRO_INTEGRATION_H_
#define PEMCAL_MODELS_IMU_GYRO_INTEGRATION_H_

#include <cmath>

#include "framework/eigen_types.h"
#include "framework/rotation.h"
#include "framework/scalar.h"
#include "framework/small_linear_algebra.h"

namespace pemcal {
namespace imu {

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
  GyroIntegration(const Vec3<T>& gyro_bias,
                  const Mat3<T>& gain_inverse,
                  const Mat3<T>& gyro_noise_cov)
      : gyro_bias_(gyro_bias),
        gain_inverse_(gain_inverse),
        gyro_noise_cov_(gain_inverse * gyro_noise_cov * gain_inverse.transpose()),
        bias_value_(ValuesOf(gyro_bias)),
        gain_inverse_value_(ValuesOf(gain_inverse)),
        noise_value_(ValuesOf(gyro_noise_cov_)),
        bias_is_constant_(LanesAllZero(gyro_bias) && LanesAllZero(gain_inverse)),
        noise_is_constant_(LanesAllZero(gyro_noise_cov_)) {}

  State Propagate(
      const State& q, const Vec3<double>& y_gyro, double dt, Mat3<T>* F, Mat3<T>* Q) const {
    // Each shortcut below computes the values of the general path with the
    // same operations in the same order, so that a pass whose lanes do not
    // reach b_g, G or Sigma_g (one chunk of several,
    // framework/lockstep_gram.h) computes the same bits as one whose lanes
    // do (test: LockstepGram.AutoDiffOutputsAreTheSameBitsForAnySplitAndThreadCount).
    State q_next;
    if (bias_is_constant_) {
      // b_g and G are not differentiated (fixed, or plain double): the
      // increment Exp(dt G^-1 (y_g - b_g)) is a constant, computed in
      // double and applied with dual-by-double products.
      q_next = Normalized<T>(
          QuatProduct(q, ExpQuat<double>(Increment(gain_inverse_value_, y_gyro, bias_value_, dt))));
    } else {
      q_next = Normalized<T>(
          QuatProduct(q, ExpQuat<T>(Increment(gain_inverse_, y_gyro, gyro_bias_, dt))));
    }
    const Mat3<T> R = RotationMatrix<T>(q_next);
    F->setIdentity();
    if (noise_is_constant_) {
      // Q = R (dt^2 Sigma_g) R^T with dual-by-double products.
      RotatedNoise(R, Mat3<double>((dt * dt) * noise_value_), Q);
    } else {
      RotatedNoise(R, Mat3<T>(T(dt * dt) * gyro_noise_cov_), Q);
    }
    return q_next;
  }

  /// Exp(dx) (.) q: the left (navigation-frame) deviation.
  State Retract(const State& q, const Vec3<T>& dx) const {
    return Normalized<T>(QuatProduct(ExpQuat<T>(dx), q));
  }

 private:
  // dt G^-1 (y_g - b_g), written out (the same order for every scalar).
  template <typename S>
  static Vec3<S> Increment(const Mat3<S>& gain_inverse,
                           const Vec3<double>& y_gyro,
                           const Vec3<S>& bias,
                           double dt) {
    Vec3<S> rate_error;
    for (int i = 0; i < 3; ++i) rate_error[i] = y_gyro[i] - bias[i];
    Vec3<S> phi;
    for (int i = 0; i < 3; ++i) phi[i] = Dot3(gain_inverse.row(i), rate_error) * dt;
    return phi;
  }

  // Q = R sigma R^T: R sigma, then the lower triangle of the symmetric result.
  template <typename S>
  static void RotatedNoise(const Mat3<T>& R, const Mat3<S>& sigma, Mat3<T>* Q) {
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
  }

  Vec3<T> gyro_bias_;
  Mat3<T> gain_inverse_;
  Mat3<T> gyro_noise_cov_;  ///< covariance of the rate error G^-1 v
  Vec3<double> bias_value_;
  Mat3<double> gain_inverse_value_;
  Mat3<double> noise_value_;
  bool bias_is_constant_;
  bool noise_is_constant_;
};

}  // namespace imu
}  // namespace pemcal

#endif  // PEMCAL_MODELS_IMU_GYRO_INTEGRATION_H_
