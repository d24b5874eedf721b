#include "models/imu/ellipsoid_fit.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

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

namespace {

using Row = Eigen::Matrix<double, 10, 1>;
using Scatter = Eigen::Matrix<double, 10, 10>;

// The design row of sample y, centred and scaled: u = (y - mu) / s.
Row DesignRow(const Eigen::Vector3d& y, const Eigen::Vector3d& mu, double s) {
  const Eigen::Vector3d u = (y - mu) / s;
  Row row;
  row << u.x() * u.x(), u.y() * u.y(), u.z() * u.z(), 2 * u.x() * u.y(), 2 * u.x() * u.z(),
      2 * u.y() * u.z(), u.x(), u.y(), u.z(), 1.0;
  return row;
}

// The plane check of the file comment, on the samples with keep[i] (all
// when keep is empty).
bool CoversMoreThanAPlane(const std::vector<Eigen::Vector3d>& samples,
                          const std::vector<char>& keep) {
  Eigen::Vector3d mu = Eigen::Vector3d::Zero();
  int n = 0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (keep.empty() || keep[i]) mu += samples[i], ++n;
  }
  if (n == 0) return false;
  mu /= n;
  Eigen::Matrix3d spread = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (keep.empty() || keep[i]) spread += (samples[i] - mu) * (samples[i] - mu).transpose();
  }
  const Eigen::Vector3d extent =
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(spread).eigenvalues();
  return extent[0] > kMinThickness * kMinThickness * extent[2];
}

// The quadric of the smallest eigenvector of `scatter` (centred by mu,
// scaled by s) as D and o; fit.ok false with fit.why when it is not an
// ellipsoid. The residual is not computed here.
EllipsoidFit FitScatter(const Scatter& scatter, const Eigen::Vector3d& mu, double s) {
  EllipsoidFit fit;
  const Eigen::SelfAdjointEigenSolver<Scatter> eig(scatter);
  if (eig.info() != Eigen::Success) {
    fit.why = "the eigen decomposition of the design did not converge";
    return fit;
  }
  fit.eigenvalue_ratio =
      eig.eigenvalues()[1] > 0.0 ? std::max(0.0, eig.eigenvalues()[0]) / eig.eigenvalues()[1] : 1.0;
  const Row v = eig.eigenvectors().col(0);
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
    fit.why =
        "the samples lie on a quadric that is not an ellipsoid (not one field of constant "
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
  fit.D =
      s * std::sqrt(k) * ea.eigenvectors() * inv_sqrt.asDiagonal() * ea.eigenvectors().transpose();
  fit.o = mu + s * o_u;
  fit.ok = fit.D.allFinite() && fit.o.allFinite();
  if (!fit.ok) fit.why = "the fit is not finite";
  return fit;
}

// |D^-1 (y - o)| - 1 of every sample.
std::vector<double> NormResiduals(const EllipsoidFit& fit,
                                  const std::vector<Eigen::Vector3d>& samples) {
  const Eigen::Matrix3d D_inv = fit.D.inverse();
  std::vector<double> r(samples.size());
  for (std::size_t i = 0; i < samples.size(); ++i)
    r[i] = (D_inv * (samples[i] - fit.o)).norm() - 1.0;
  return r;
}

// Centre and scale of the samples for conditioning; false when they do not vary.
bool Conditioning(const std::vector<Eigen::Vector3d>& samples, Eigen::Vector3d* mu, double* s) {
  const int n = static_cast<int>(samples.size());
  mu->setZero();
  for (const auto& y : samples) *mu += y;
  *mu /= n;
  *s = 0.0;
  for (const auto& y : samples) *s += (y - *mu).squaredNorm();
  *s = std::sqrt(*s / n);
  return *s > 0.0 && std::isfinite(*s);
}

const char* const kPlanar =
    "the directions cover too little of the sphere: the samples lie on a plane (turn about at "
    "least two axes not parallel to the field)";

}  // namespace

EllipsoidFit FitEllipsoid(const std::vector<Eigen::Vector3d>& samples) {
  EllipsoidFit fit;
  const int n = static_cast<int>(samples.size());
  if (n < 20) {
    fit.why =
        std::to_string(n) + " samples; the ellipsoid fit needs at least 20 in varied directions";
    return fit;
  }
  Eigen::Vector3d mu;
  double s;
  if (!Conditioning(samples, &mu, &s)) {
    fit.why = "the samples do not vary";
    return fit;
  }
  // Coverage: samples of one vector turned about a single axis lie on a
  // plane (a circle through the ellipsoid), where every quadric that contains
  // that conic fits as well as the ellipsoid.
  if (!CoversMoreThanAPlane(samples, {})) {
    fit.why = kPlanar;
    return fit;
  }
  Scatter scatter = Scatter::Zero();
  for (const auto& y : samples) {
    const Row row = DesignRow(y, mu, s);
    scatter.noalias() += row * row.transpose();
  }
  fit = FitScatter(scatter, mu, s);
  if (!fit.ok) return fit;
  double sq = 0.0;
  for (double e : NormResiduals(fit, samples)) sq += e * e;
  fit.rms_residual = std::sqrt(sq / n);
  fit.ok = std::isfinite(fit.rms_residual);
  if (!fit.ok) fit.why = "the fit is not finite";
  return fit;
}

EllipsoidFit FitEllipsoidRobust(const std::vector<Eigen::Vector3d>& samples,
                                const std::vector<double>& t,
                                const RobustEllipsoidOptions& options) {
  const int n = static_cast<int>(samples.size());
  EllipsoidFit plain = FitEllipsoid(samples);
  if (!plain.ok && n >= 20 && plain.why == kPlanar) return plain;
  Eigen::Vector3d mu;
  double s;
  if (n < 20 || !Conditioning(samples, &mu, &s)) return plain;
  // One scatter per window, each normalised to unit weight.
  std::vector<int> window(n);
  const double t0 = t.front();
  int windows = 0;
  for (int i = 0; i < n; ++i) {
    window[i] = static_cast<int>(std::floor((t[i] - t0) / options.window_s));
    windows = std::max(windows, window[i] + 1);
  }
  std::vector<Scatter> scatter(windows, Scatter::Zero());
  std::vector<int> count(windows, 0);
  for (int i = 0; i < n; ++i) {
    const Row row = DesignRow(samples[i], mu, s);
    scatter[window[i]].noalias() += row * row.transpose();
    ++count[window[i]];
  }
  std::vector<char> kept_window(windows, 0);
  int occupied = 0;
  for (int w = 0; w < windows; ++w) {
    if (count[w] > 0) {
      scatter[w] /= count[w];
      kept_window[w] = 1;
      ++occupied;
    }
  }
  // Greedy: drop the window that fits worst until every kept window fits.
  EllipsoidFit fit;
  int kept = occupied;
  std::vector<double> window_rms(windows);
  for (;;) {
    Scatter sum = Scatter::Zero();
    for (int w = 0; w < windows; ++w) {
      if (kept_window[w]) sum += scatter[w];
    }
    fit = FitScatter(sum, mu, s);
    if (!fit.ok) break;
    const std::vector<double> r = NormResiduals(fit, samples);
    std::fill(window_rms.begin(), window_rms.end(), 0.0);
    for (int i = 0; i < n; ++i) window_rms[window[i]] += r[i] * r[i];
    for (int w = 0; w < windows; ++w) {
      if (count[w] > 0) window_rms[w] = std::sqrt(window_rms[w] / count[w]);
    }
    int worst = -1;
    for (int w = 0; w < windows; ++w) {
      if (kept_window[w] && (worst < 0 || window_rms[w] > window_rms[worst])) worst = w;
    }
    if (window_rms[worst] <= options.tolerance) break;
    if (2 * (kept - 1) < occupied) {
      fit.ok = false;
      fit.why = "no part of the log holding at least half of it sees one field of constant norm";
      break;
    }
    kept_window[worst] = 0;
    --kept;
  }
  if (!fit.ok) return plain;  // the plain fit or its reason
  fit.kept.assign(n, 0);
  for (int i = 0; i < n; ++i) fit.kept[i] = kept_window[window[i]];
  if (!CoversMoreThanAPlane(samples, fit.kept)) {
    EllipsoidFit out;
    out.why = kPlanar;
    return out;
  }
  fit.dropped_windows = occupied - kept;
  double sq = 0.0;
  int m = 0;
  const std::vector<double> r = NormResiduals(fit, samples);
  for (int i = 0; i < n; ++i) {
    if (fit.kept[i]) sq += r[i] * r[i], ++m;
  }
  fit.rms_residual = std::sqrt(sq / m);
  return fit;
}

EllipsoidFit FitSphereStart(const std::vector<Eigen::Vector3d>& samples,
                            const std::vector<char>& keep) {
  // |y|^2 = 2 o . y + c, linear in (o, c); r^2 = c + |o|^2.
  Eigen::Matrix4d normal = Eigen::Matrix4d::Zero();
  Eigen::Vector4d rhs = Eigen::Vector4d::Zero();
  std::vector<double> norms;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (!keep.empty() && !keep[i]) continue;
    const Eigen::Vector4d row(2 * samples[i].x(), 2 * samples[i].y(), 2 * samples[i].z(), 1.0);
    normal.noalias() += row * row.transpose();
    rhs += row * samples[i].squaredNorm();
    norms.push_back(samples[i].norm());
  }
  EllipsoidFit fit;
  if (norms.empty()) {
    fit.why = "no samples";
    return fit;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eig(normal);
  const Eigen::Vector4d x = normal.ldlt().solve(rhs);
  const double r2 = x[3] + x.head<3>().squaredNorm();
  std::nth_element(norms.begin(), norms.begin() + norms.size() / 2, norms.end());
  const double median_norm = norms[norms.size() / 2];
  // Conditioned (the directions span a cap wide enough to place the
  // centre) and a radius within a factor of 2 of the median norm.
  if (eig.info() == Eigen::Success && eig.eigenvalues()[0] > 1e-8 * eig.eigenvalues()[3] &&
      x.allFinite() && r2 > 0.25 * median_norm * median_norm &&
      r2 < 4.0 * median_norm * median_norm) {
    fit.D = Eigen::Matrix3d::Identity() * std::sqrt(r2);
    fit.o = x.head<3>();
    fit.why = "sphere";
  } else {
    fit.D = Eigen::Matrix3d::Identity() * median_norm;
    fit.o.setZero();
    fit.why = "median norm";
  }
  fit.ok = median_norm > 0.0 && std::isfinite(median_norm);
  fit.kept = keep;
  double sq = 0.0;
  int m = 0;
  const std::vector<double> r = NormResiduals(fit, samples);
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (keep.empty() || keep[i]) sq += r[i] * r[i], ++m;
  }
  fit.rms_residual = std::sqrt(sq / std::max(1, m));
  return fit;
}

}  // namespace imu
}  // namespace pemcal
