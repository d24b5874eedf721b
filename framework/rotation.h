// Unit-quaternion and SO(3) helpers, templated on the scalar T.
//
// Conventions (docs/theory.md section 1):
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

/// a (.) b, Eigen's formula term for term, for factors of possibly different
/// scalar types: a Jet quaternion times a constant double one costs scalings
/// of the derivative lanes only.
template <typename T, typename U>
Quat<T> QuatProduct(const Quat<T>& a, const Quat<U>& b) {
  return Quat<T>(a.w() * b.w() - a.x() * b.x() - a.y() * b.y() - a.z() * b.z(),
                 a.w() * b.x() + a.x() * b.w() + a.y() * b.z() - a.z() * b.y(),
                 a.w() * b.y() + a.y() * b.w() + a.z() * b.x() - a.x() * b.z(),
                 a.w() * b.z() + a.z() * b.w() + a.x() * b.y() - a.y() * b.x());
}

/// R(q) for a unit quaternion: Eigen's toRotationMatrix() with its constants
/// as doubles, which gives the same values without Jet-by-Jet products for
/// the factors 2 and 1.
template <typename T>
Mat3<T> RotationMatrix(const Quat<T>& q) {
  const T tx = 2.0 * q.x();
  const T ty = 2.0 * q.y();
  const T tz = 2.0 * q.z();
  const T twx = tx * q.w();
  const T twy = ty * q.w();
  const T twz = tz * q.w();
  const T txx = tx * q.x();
  const T txy = ty * q.x();
  const T txz = tz * q.x();
  const T tyy = ty * q.y();
  const T tyz = tz * q.y();
  const T tzz = tz * q.z();
  Mat3<T> r;
  r(0, 0) = 1.0 - (tyy + tzz);
  r(0, 1) = txy - twz;
  r(0, 2) = txz + twy;
  r(1, 0) = txy + twz;
  r(1, 1) = 1.0 - (txx + tzz);
  r(1, 2) = tyz - twx;
  r(2, 0) = txz - twy;
  r(2, 1) = tyz + twx;
  r(2, 2) = 1.0 - (txx + tyy);
  return r;
}

/// Exp: rotation vector (rad) -> unit quaternion, half-angle convention.
template <typename T>
Quat<T> ExpQuat(const Vec3<T>& phi) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  // Written out: the same order of operations for every scalar type.
  const T theta2 = phi[0] * phi[0] + (phi[1] * phi[1] + phi[2] * phi[2]);
  if (ValueOf(theta2) < 1e-16) {
    // cos(t/2) = 1 - t^2/8 + ..., sin(t/2)/t = 1/2 - t^2/48 + ...; the
    // truncation error is below 1e-33 here, and the expressions stay smooth
    // at phi = 0, where sqrt(theta2) would have an infinite derivative.
    const T half_sinc = T(0.5) - theta2 / T(48.0);
    return Quat<T>(
        T(1.0) - theta2 / T(8.0), half_sinc * phi.x(), half_sinc * phi.y(), half_sinc * phi.z());
  }
  const T theta = sqrt(theta2);
  // theta * 0.5 equals theta / 2 exactly, without a Jet division.
  const T half_theta = theta * 0.5;
  const T k = sin(half_theta) / theta;
  return Quat<T>(cos(half_theta), k * phi.x(), k * phi.y(), k * phi.z());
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
/// (docs/theory.md section 3.3). up_b need not be normalised.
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
