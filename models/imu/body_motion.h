// The body's own acceleration as filter states, beside the attitude: the
// motion model of hand-held logs, shared by the IMU plugins. Templated on
// the scalar T (framework/ekf.h, ProcessModel and MeasurementModel concepts).
//
// Why states and not noise (docs/theory.md section 6.9): while a hand turns
// the sensor it also moves it, and the accelerometer reads that
// acceleration beside gravity. As white noise (accelerometer.motion_noise_log_sd)
// it only inflates S; the hand's path is smooth, so its acceleration at one
// sample predicts the next, and a state that carries it lets the filter
// tell it from a tilt (which the gyroscope fixes) and from D and b_a.
//
// Model. a, the acceleration of the body in the navigation frame (m/s^2), is
// zero at rest and, on the samples where the body moves, a first-order
// Gauss-Markov (Singer) process of each navigation axis,
//   a_{k+1} = phi_k a_k + w_k,   phi_k = exp(-dt_k / tau),
//   w_k ~ N(0, diag(s_h^2, s_h^2, s_v^2) (1 - phi_k^2)),
// stationary with s.d. s_h horizontally, s_v vertically and correlation time
// tau (s). When sample k+1 is at rest, a_{k+1} = 0 exactly (the hand has
// stopped): F and Q are zero for a there, so a rest's accelerometer samples
// see gravity only, as in the model without motion.
//
// State x = (q_nb, a); error state (eta, delta a) in R^6, eta the
// navigation-frame left deviation of gyro_integration.h (q = Exp(eta) (.) q~).
// Input u = (y_g, m): the gyroscope sample of the step's start and m = 1
// when the step's end sample moves (0 at rest).
//   F = diag(1, 1, 1, phi, phi, phi) (0 for a into a rest sample),
//   Q = blockdiag(Q_attitude, (1 - phi^2) diag(s_h^2, s_h^2, s_v^2)).
// Accelerometer: y_a = D R(q)^T (f + a) + b_a + e, f = (0, 0, g),
//   H = [D R^T [f + a]x,  D R^T]
// (from R(Exp(eta) q~)^T v = R~^T v + R~^T [v]x eta + O(eta^2)); with a
// horizontal, the yaw column of H is no longer zero.
#ifndef PEMCAL_MODELS_IMU_BODY_MOTION_H_
#define PEMCAL_MODELS_IMU_BODY_MOTION_H_

#include <cmath>

#include "framework/eigen_types.h"
#include "framework/rotation.h"
#include "framework/small_linear_algebra.h"
#include "models/imu/gyro_integration.h"

namespace pemcal {
namespace imu {

/// The attitude and the body's navigation-frame acceleration (m/s^2).
template <typename T>
struct MotionState {
  Quat<T> q = Quat<T>::Identity();
  Vec3<T> a = Vec3<T>::Zero();
};

/// The motion model's parameters, in the units of the file comment.
template <typename T>
struct BodyMotionParameters {
  T horizontal_sd;  ///< s_h (m/s^2)
  T vertical_sd;    ///< s_v (m/s^2)
  T time_constant;  ///< tau (s)
};

/// Process model: gyroscope integration of the attitude and the Singer
/// acceleration of the file comment.
template <typename T>
class BodyMotionProcess {
 public:
  using Scalar = T;
  using State = MotionState<T>;
  static constexpr int kTangentDim = 6;
  static constexpr int kInputDim = 4;
  /// dt = 0: the attitude is held (gyro_integration.h) and so is a, which
  /// is zero there (a held step lies inside a rest).
  static constexpr bool kHoldsAtZeroPeriod = true;

  BodyMotionProcess(const GyroIntegration<T>& attitude, const BodyMotionParameters<T>& motion)
      : attitude_(attitude),
        variance_{motion.horizontal_sd * motion.horizontal_sd,
                  motion.horizontal_sd * motion.horizontal_sd,
                  motion.vertical_sd * motion.vertical_sd},
        rate_(T(1.0) / motion.time_constant) {}

  State Propagate(const State& x,
                  const Vec<double, kInputDim>& u,
                  double dt,
                  Mat<T, 6, 6>* F,
                  Mat<T, 6, 6>* Q) const {
    using std::exp;
    Mat3<T> F_att, Q_att;
    State out;
    out.q = attitude_.Propagate(x.q, Vec3<double>(u[0], u[1], u[2]), dt, &F_att, &Q_att);
    F->setZero();
    Q->setZero();
    F->template topLeftCorner<3, 3>() = F_att;
    Q->template topLeftCorner<3, 3>() = Q_att;
    if (u[3] > 0.5) {
      const T phi = exp(-dt * rate_);
      const T keep = T(1.0) - phi * phi;
      for (int i = 0; i < 3; ++i) {
        out.a[i] = phi * x.a[i];
        (*F)(3 + i, 3 + i) = phi;
        (*Q)(3 + i, 3 + i) = variance_[i] * keep;
      }
    } else {
      out.a.setZero();  // into a rest: the hand has stopped
    }
    return out;
  }

  /// (Exp(eta) (.) q, a + delta a).
  State Retract(const State& x, const Vec<T, 6>& dx) const {
    State out;
    out.q = attitude_.Retract(x.q, Vec3<T>(dx[0], dx[1], dx[2]));
    for (int i = 0; i < 3; ++i) out.a[i] = x.a[i] + dx[3 + i];
    return out;
  }

  /// The stationary variance of a per navigation axis ((m/s^2)^2): the
  /// prior of a part that starts in motion.
  const Vec3<T>& StationaryVariance() const { return variance_; }

 private:
  GyroIntegration<T> attitude_;
  Vec3<T> variance_;
  T rate_;  ///< 1 / tau
};

/// Measurement model: the accelerometer sees gravity and the body's
/// acceleration, y_a = D R^T (f + a) + b_a (file comment).
template <typename T>
class MotionGravityMeasurement {
 public:
  using Scalar = T;
  static constexpr int kMeasDim = 3;
  static constexpr int kJacobianColumns = 6;  ///< every column of H can be nonzero

  MotionGravityMeasurement(const Mat3<T>& gain, const Vec3<T>& bias, double gravity)
      : gain_(gain), bias_(bias), gravity_(gravity) {}

  Vec3<T> Predict(const MotionState<T>& x, Mat<T, 3, 6>* H) const {
    const Mat3<T> R = RotationMatrix<T>(x.q);
    const Vec3<T> v(x.a[0], x.a[1], x.a[2] + gravity_);  // f + a in n
    Mat3<T> Rt;
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) Rt(i, j) = R(j, i);
    }
    Vec3<T> f_b;
    for (int i = 0; i < 3; ++i) f_b[i] = Dot3(Rt.row(i), v);
    // [v]x = [[0, -v2, v1], [v2, 0, -v0], [-v1, v0, 0]].
    Mat3<T> RtV;
    for (int i = 0; i < 3; ++i) {
      RtV(i, 0) = Rt(i, 1) * v[2] - Rt(i, 2) * v[1];
      RtV(i, 1) = Rt(i, 2) * v[0] - Rt(i, 0) * v[2];
      RtV(i, 2) = Rt(i, 0) * v[1] - Rt(i, 1) * v[0];
    }
    Vec3<T> y_hat;
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        (*H)(i, j) = Dot3(gain_.row(i), RtV.col(j));
        (*H)(i, 3 + j) = Dot3(gain_.row(i), Rt.col(j));
      }
      y_hat[i] = Dot3(gain_.row(i), f_b) + bias_[i];
    }
    return y_hat;
  }

 private:
  Mat3<T> gain_;
  Vec3<T> bias_;
  double gravity_;
};

}  // namespace imu
}  // namespace pemcal

#endif  // PEMCAL_MODELS_IMU_BODY_MOTION_H_
