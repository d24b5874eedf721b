#include "models/imu/ellipsoid_fit.h"

#include <cmath>

#include <Eigen/Eigenvalues>

namespace pemcal {
namespace imu {

namespace {
// The samples' thinnest extent (s.d. along the least spread direction) must
// be at least a tenth of their widest: turns about one axis put the samples
// on a plane, whose thickness is the noise over the circle's radius (0.038
// for noise of 1 % of the field and a dip of 68 deg, tests/models/
// magnetometer_test.cc); turns about two or more axes give about 0.5.
constexpr double kMinThickness = 0.1;
}  // namespace

EllipsoidFit FitEllipsoid(const std::vector<Eigen::Vector3d>& samples) {
  EllipsoidFit fit;
  const int n = static_cast<int>(samples.size());
  if (n < 20) {
    fit.why = std::to_string(n) + " samples; the ellipsoid fit needs at least 20 in varied directions";
    return fit;
  }
  // Centre and scale for conditioning: u = (y - mu) / s.
  Eigen::Vector3d mu = Eigen::Vector3d::Zero();
  for (const auto& y : samples) mu += y;
  mu /= n;
  double s = 0.0;
  for (const auto& y : samples) s += (y - mu).squaredNorm();
  s = std::sqrt(s / n);
  if (!(s > 0.0) || !std::isfinite(s)) {
    fit.why = "the samples do not vary";
    return fit;
  }
  // Coverage: samples of one vector turned about a single axis lie on a
  // plane (a circle through the ellipsoid), where every quadric that contains
  // that conic fits as well as the ellipsoid.
  Eigen::Matrix3d spread = Eigen::Matrix3d::Zero();
  for (const auto& y : samples) spread += (y - mu) * (y - mu).transpose();
  const Eigen::Vector3d extent = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(spread).eigenvalues();
  if (!(extent[0] > kMinThickness * kMinThickness * extent[2])) {
    fit.why = "the directions cover too little of the sphere: the samples lie on a plane (turn "
              "about at least two axes not parallel to the field)";
    return fit;
  }
  Eigen::Matrix<double, 10, 10> scatter = Eigen::Matrix<double, 10, 10>::Zero();
  for (const auto& y : samples) {
    const Eigen::Vector3d u = (y - mu) / s;
    Eigen::Matrix<double, 10, 1> row;
    row << u.x() * u.x(), u.y() * u.y(), u.z() * u.z(), 2 * u.x() * u.y(), 2 * u.x() * u.z(),
        2 * u.y() * u.z(), u.x(), u.y(), u.z(), 1.0;
    scatter.noalias() += row * row.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 10, 10>> eig(scatter);
  if (eig.info() != Eigen::Success) {
    fit.why = "the eigen decomposition of the design did not converge";
    return fit;
  }
  fit.eigenvalue_ratio = eig.eigenvalues()[1] > 0.0
                             ? std::max(0.0, eig.eigenvalues()[0]) / eig.eigenvalues()[1]
                             : 1.0;
  const Eigen::Matrix<double, 10, 1> v = eig.eigenvectors().col(0);
  Eigen::Matrix3d A;
  A << v[0], v[3], v[4], v[3], v[1], v[5], v[4], v[5], v[2];
  Eigen::Vector3d b(v[6], v[7], v[8]);
  double c = v[9];
  if (A.trace() < 0.0) {
    A = -A;
    b = -b;
    c = -c;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> ea(A);
  if (!(ea.eigenvalues()[0] > 1e-9 * ea.eigenvalues()[2])) {
    fit.why = "the samples lie on a quadric that is not an ellipsoid (not one field of constant "
              "norm, or too few directions)";
    return fit;
  }
  const Eigen::Vector3d o_u = -0.5 * ea.eigenvectors() *
                              (ea.eigenvectors().transpose() * b).cwiseQuotient(ea.eigenvalues());
  const double k = o_u.dot(A * o_u) - c;
  if (!(k > 0.0)) {
    fit.why = "the fitted quadric is empty (the samples are not on an ellipsoid)";
    return fit;
  }
  // M_y = A / (k s^2); D = M_y^-1/2 = s sqrt(k) A^-1/2.
  const Eigen::Vector3d inv_sqrt = ea.eigenvalues().cwiseSqrt().cwiseInverse();
  fit.D = s * std::sqrt(k) * ea.eigenvectors() * inv_sqrt.asDiagonal() *
          ea.eigenvectors().transpose();
  fit.o = mu + s * o_u;
  const Eigen::Matrix3d D_inv = fit.D.inverse();
  double sq = 0.0;
  for (const auto& y : samples) {
    const double e = (D_inv * (y - fit.o)).norm() - 1.0;
    sq += e * e;
  }
  fit.rms_residual = std::sqrt(sq / n);
  fit.ok = std::isfinite(fit.rms_residual);
  if (!fit.ok) fit.why = "the fit is not finite";
  return fit;
}

}  // namespace imu
}  // namespace pemcal
