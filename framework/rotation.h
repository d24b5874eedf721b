// Unit-quaternion and SO(3) helpers, templated on the scalar T.
//
// Conventions (THEORY.md section 1):
//  * Hamilton product, scalar first: q = (w, x, y, z). Eigen::Quaternion is
//    Hamilton; its constructor takes (w, x, y, z) while coeffs() stores
//    (x, y, z, w). q * p is the Hamilton product q (.) p.
//  * A state quaternion is q_nb: v_n = R(q_nb) v_b. R(q) is
//    Eigen's toRotationMatrix().
//  * Exp(phi) = (cos(|phi|/2), sin(|phi|/2) phi/|phi|), so R(Exp(phi)) =
//    exp([phi]x) (Rodrigues). Kok's expq(v) is Exp(2 v).
//  * Skew(a) b = a x b.
// Small-angle branches use Taylor forms so that the derivative lanes of a Jet
// stay finite and correct at phi = 0 exactly.
#ifndef PEMCAL_FRAMEWORK_ROTATION_H_
#define PEMCAL_FRAMEWORK_ROTATION_H_

#include <cmath>

#include "framework/eigen_types.h"
#include "framework/scalar.h"

namespace pemcal {

/// [a]x, the cross-product matrix: Skew(a) * b == a.cross(b).
template <typename T>
Mat3<T> Skew(const Vec3<T>& a) {
  Mat3<T> m;
  m << T(0), -a.z(), a.y(), a.z(), T(0), -a.x(), -a.y(), a.x(), T(0);
  return m;
}

/// Exp: rotation vector (rad) -> unit quaternion, half-angle convention.
template <typename T>
Quat<T> ExpQuat(const Vec3<T>& phi) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  const T theta2 = phi.squaredNorm();
  if (ValueOf(theta2) < 1e-16) {
    // cos(t/2) = 1 - t^2/8 + ..., sin(t/2)/t = 1/2 - t^2/48 + ...; the
    // truncation error is below 1e-33 here, and the expressions stay smooth
    // at phi = 0, where sqrt(theta2) would have an infinite derivative.
    const T half_sinc = T(0.5) - theta2 / T(48.0);
    return Quat<T>(T(1.0) - theta2 / T(8.0), half_sinc * phi.x(), half_sinc * phi.y(),
                   half_sinc * phi.z());
  }
  const T theta = sqrt(theta2);
  const T k = sin(theta / T(2.0)) / theta;
  return Quat<T>(cos(theta / T(2.0)), k * phi.x(), k * phi.y(), k * phi.z());
}

/// Log: unit quaternion -> rotation vector with |phi| <= pi (double only,
/// used by tests and reports).
inline Vec3<double> LogQuat(const Quat<double>& q_in) {
  Quat<double> q = q_in.w() < 0.0 ? Quat<double>(-q_in.coeffs()) : q_in;
  const double vn = q.vec().norm();
  if (vn < 1e-12) return 2.0 * q.vec();
  return 2.0 * std::atan2(vn, q.w()) / vn * q.vec();
}

/// Left Jacobian of SO(3): Exp(phi + d) ~= Exp(J_l(phi) d) (.) Exp(phi).
template <typename T>
Mat3<T> LeftJacobian(const Vec3<T>& phi) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  const T theta2 = phi.squaredNorm();
  const Mat3<T> K = Skew(phi);
  if (ValueOf(theta2) < 1e-10) {
    return Mat3<T>::Identity() + T(0.5) * K + K * K / T(6.0);
  }
  const T theta = sqrt(theta2);
  return Mat3<T>::Identity() + (T(1.0) - cos(theta)) / theta2 * K +
         (theta - sin(theta)) / (theta2 * theta) * K * K;
}

/// The quaternion q_nb with yaw = 0 (ZYX Euler: R = R_y(pitch) R_x(roll))
/// whose body-frame "up" direction R(q)^T e_z is the unit vector along
/// up_b. This is the yaw gauge of an accelerometer-only model
/// (THEORY.md section 3.3). up_b need not be normalised.
/// Singular only at pitch = +-90 deg, where roll is undefined.
template <typename T>
Quat<T> TiltFromUp(const Vec3<T>& up_b) {
  using std::atan2;
  using std::cos;
  using std::sin;
  using std::sqrt;
  const T roll = atan2(up_b.y(), up_b.z());
  const T pitch = atan2(-up_b.x(), sqrt(up_b.y() * up_b.y() + up_b.z() * up_b.z()));
  const Quat<T> q_roll(cos(roll / T(2.0)), sin(roll / T(2.0)), T(0), T(0));
  const Quat<T> q_pitch(cos(pitch / T(2.0)), T(0), sin(pitch / T(2.0)), T(0));
  return q_pitch * q_roll;
}

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_ROTATION_H_
