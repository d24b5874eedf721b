// Conventions (docs/theory.md T1): Hamilton quaternions, q_nb, half-angle Exp,
// Eigen's (w, x, y, z) constructor vs its (x, y, z, w) storage, and body-rate
// integration on the right. Each convention has a test that its mirror
// image would fail.
#include "framework/rotation.h"

#include <gtest/gtest.h>

#include <cmath>

#include "framework/dual.h"

namespace pemcal {
namespace {

Eigen::Matrix3d Rodrigues(const Eigen::Vector3d& phi) {
  const double t = phi.norm();
  const Eigen::Matrix3d K = Skew<double>(phi / t);
  return Eigen::Matrix3d::Identity() + std::sin(t) * K + (1.0 - std::cos(t)) * K * K;
}

TEST(Rotation, ExpMatchesRodrigues) {
  for (const Eigen::Vector3d& phi : {Eigen::Vector3d(0.3, -0.2, 0.9),
                                     Eigen::Vector3d(2.5, 1.0, -0.4),
                                     Eigen::Vector3d(1e-3, 0, 0)}) {
    const Eigen::Matrix3d R = ExpQuat<double>(phi).toRotationMatrix();
    EXPECT_LT((R - Rodrigues(phi)).cwiseAbs().maxCoeff(), 1e-15 * 4) << phi.transpose();
  }
}

TEST(Rotation, ExpUsesTheHalfAngle) {
  // Exp(phi) has scalar part cos(|phi|/2): a rotation by pi about z is (0,0,0,1).
  const Quat<double> q = ExpQuat<double>(Eigen::Vector3d(0, 0, M_PI));
  EXPECT_NEAR(q.w(), 0.0, 1e-15);
  EXPECT_NEAR(q.z(), 1.0, 1e-15);
}

TEST(Rotation, ProductIsHamiltonAndComposesMatrices) {
  const Quat<double> q = ExpQuat<double>(Eigen::Vector3d(0.3, -0.5, 0.2));
  const Quat<double> p = ExpQuat<double>(Eigen::Vector3d(-1.1, 0.4, 0.7));
  const Eigen::Matrix3d Rq = q.toRotationMatrix(), Rp = p.toRotationMatrix();
  EXPECT_LT(((q * p).toRotationMatrix() - Rq * Rp).cwiseAbs().maxCoeff(), 1e-15 * 8);
  // The mirror (JPL-like) order would give Rp * Rq, which differs here.
  EXPECT_GT(((q * p).toRotationMatrix() - Rp * Rq).cwiseAbs().maxCoeff(), 1e-2);
  // Hamilton: i * j = k.
  const Quat<double> i(0, 1, 0, 0), j(0, 0, 1, 0);
  const Quat<double> k = i * j;
  EXPECT_DOUBLE_EQ(k.z(), 1.0);
}

TEST(Rotation, EigenConstructorIsWxyzAndCoeffsIsXyzw) {
  const Quat<double> q(0.1, 0.2, 0.3, 0.4);
  EXPECT_DOUBLE_EQ(q.w(), 0.1);
  EXPECT_DOUBLE_EQ(q.x(), 0.2);
  EXPECT_DOUBLE_EQ(q.coeffs()[0], 0.2);  // x first in storage
  EXPECT_DOUBLE_EQ(q.coeffs()[3], 0.1);  // w last in storage
}

TEST(Rotation, RotationMatrixMapsBodyToNav) {
  // q_nb = rotation by +90 deg about nav z: the body x axis points along nav y.
  const Quat<double> q_nb = ExpQuat<double>(Eigen::Vector3d(0, 0, M_PI / 2));
  const Eigen::Vector3d x_n = q_nb.toRotationMatrix() * Eigen::Vector3d::UnitX();
  EXPECT_NEAR(x_n.y(), 1.0, 1e-15);
}

TEST(Rotation, IntegratingAConstantBodyRateOnTheRight) {
  // 1 s of omega = (0, 0, pi/2) in 100 steps from a tilted start q0 = R_x(90):
  // q_{t+1} = q_t (.) Exp(T omega) gives R_x(90) R_z(90) (body-frame rate).
  const Quat<double> q0 = ExpQuat<double>(Eigen::Vector3d(M_PI / 2, 0, 0));
  Quat<double> q = q0;
  const Eigen::Vector3d omega(0, 0, M_PI / 2);
  for (int k = 0; k < 100; ++k) q = q * ExpQuat<double>(omega * 0.01);
  const Eigen::Matrix3d Rz90 =
      Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3d expected = q0.toRotationMatrix() * Rz90;
  EXPECT_LT((q.toRotationMatrix() - expected).cwiseAbs().maxCoeff(), 1e-13);
  // Integrating on the left (a nav-frame rate) is the mirror image, and differs.
  EXPECT_GT((q.toRotationMatrix() - Rz90 * q0.toRotationMatrix()).cwiseAbs().maxCoeff(), 0.5);
}

TEST(Rotation, LogInvertsExp) {
  const Eigen::Vector3d phi(0.4, -1.2, 2.0);
  EXPECT_LT((LogQuat(ExpQuat<double>(phi)) - phi).norm(), 1e-14);
}

TEST(Rotation, LeftJacobianFirstOrder) {
  const Eigen::Vector3d phi(0.4, -0.3, 0.8), d(1e-6, -2e-6, 1.5e-6);
  const Quat<double> lhs = ExpQuat<double>(phi + d);
  const Quat<double> rhs = ExpQuat<double>(LeftJacobian<double>(phi) * d) * ExpQuat<double>(phi);
  EXPECT_LT((lhs.toRotationMatrix() - rhs.toRotationMatrix()).cwiseAbs().maxCoeff(), 1e-11);
}

TEST(Rotation, TiltFromUpPointsUpWithZeroYaw) {
  const Eigen::Vector3d up(-8.4, 0.07, 5.2);  // a real accelerometer reading at rest
  const Quat<double> q = TiltFromUp<double>(up);
  const Eigen::Vector3d z_b = q.toRotationMatrix().transpose() * Eigen::Vector3d::UnitZ();
  EXPECT_LT((z_b - up.normalized()).norm(), 1e-14);
  // ZYX yaw of the result is zero: R(1,0) == 0 for R = R_y R_x... more
  // generally atan2(R(1,0), R(0,0)) = 0.
  const Eigen::Matrix3d R = q.toRotationMatrix();
  EXPECT_NEAR(std::atan2(R(1, 0), R(0, 0)), 0.0, 1e-14);
}

TEST(Rotation, ExpDerivativeIsFiniteAndCorrectAtZero) {
  // The Taylor branch must carry the derivative: d Exp(t v)/dt at t = 0 is (0, v/2).
  using J = Dual<1>;
  const Eigen::Vector3d v(0.3, -0.7, 1.1);
  Vec3<J> phi;
  for (int i = 0; i < 3; ++i) phi[i] = J(0.0, 0) * v[i];
  for (int i = 0; i < 3; ++i) phi[i].v[0] = v[i];
  const Quat<J> q = ExpQuat<J>(phi);
  EXPECT_TRUE(IsFiniteAll(q.w()) && IsFiniteAll(q.x()));
  EXPECT_NEAR(q.w().v[0], 0.0, 1e-15);
  EXPECT_NEAR(q.x().v[0], v.x() / 2, 1e-15);
  EXPECT_NEAR(q.z().v[0], v.z() / 2, 1e-15);
}

}  // namespace
}  // namespace pemcal
