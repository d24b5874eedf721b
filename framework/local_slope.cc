#include "framework/local_slope.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

namespace pemcal {

namespace {

struct LocalFit {
  Eigen::Vector3d slope = Eigen::Vector3d::Zero();
  double residual_variance = 0.0;  ///< mean over the components
  double variance_factor = 0.0;    ///< [(X^T X)^-1]_11 in 1/s^2: the slope's variance per unit s^2
  bool valid = false;
};

// Least-squares cubic y ~ y_k + c0 + c1 tau + c2 tau^2 + c3 tau^3 through
// samples [b, e) (times increasing), tau = (t_i - t_k) / u with u the
// largest |t_i - t_k| (so that the 4 x 4 normal equations stay well
// conditioned whatever the log's clock and rate, and y taken relative to
// y_k so that the sums stay small); the slope at t_k is c1 / u. One pass:
// the residual sum of squares is sum |y_i - y_k|^2 - c . (X^T (y - y_k)).
// At least 5 samples (one residual degree of freedom).
LocalFit FitCubic(
    const std::vector<double>& t, const std::vector<Eigen::Vector3d>& y, int b, int e, int k) {
  LocalFit f;
  const int n = e - b;
  if (n < 5) return f;
  const double u = std::max(t[e - 1] - t[k], t[k] - t[b]);
  if (!(u > 0.0)) return f;
  double moment[7] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  Eigen::Matrix<double, 4, 3> rhs = Eigen::Matrix<double, 4, 3>::Zero();
  double sum_squares = 0.0;
  for (int i = b; i < e; ++i) {
    const double tau = (t[i] - t[k]) / u;
    const Eigen::RowVector3d dy = (y[i] - y[k]).transpose();
    sum_squares += dy.squaredNorm();
    double p = 1.0;
    for (int d = 0; d < 7; ++d, p *= tau) {
      moment[d] += p;
      if (d < 4) rhs.row(d) += p * dy;
    }
  }
  Eigen::Matrix4d normal;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) normal(r, c) = moment[r + c];
  }
  const Eigen::LDLT<Eigen::Matrix4d> ldlt(normal);
  if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 0.0)) return f;
  const Eigen::Matrix<double, 4, 3> coef = ldlt.solve(rhs);
  const Eigen::Vector4d e1 = ldlt.solve(Eigen::Vector4d::UnitY());
  if (!coef.allFinite() || !(e1[1] > 0.0)) return f;
  const double rss = std::max(0.0, sum_squares - coef.cwiseProduct(rhs).sum());
  f.slope = coef.row(1).transpose() / u;
  f.residual_variance = rss / (3.0 * (n - 4));
  f.variance_factor = e1[1] / (u * u);
  f.valid = true;
  return f;
}

// The same with a line (two parameters), for windows of 3 or 4 samples.
LocalFit FitLine(const std::vector<double>& t,
                 const std::vector<Eigen::Vector3d>& y,
                 int b,
                 int e) {
  LocalFit f;
  const int n = e - b;
  if (n < 3) return f;
  double t_mean = 0.0;
  Eigen::Vector3d y_mean = Eigen::Vector3d::Zero();
  for (int i = b; i < e; ++i) {
    t_mean += t[i];
    y_mean += y[i];
  }
  t_mean /= n;
  y_mean /= n;
  double spread = 0.0;
  Eigen::Vector3d sty = Eigen::Vector3d::Zero();
  for (int i = b; i < e; ++i) {
    const double dt = t[i] - t_mean;
    spread += dt * dt;
    sty += dt * (y[i] - y_mean);
  }
  if (!(spread > 0.0)) return f;
  f.slope = sty / spread;
  double rss = 0.0;
  for (int i = b; i < e; ++i) rss += (y[i] - y_mean - f.slope * (t[i] - t_mean)).squaredNorm();
  f.residual_variance = rss / (3.0 * (n - 2));
  f.variance_factor = 1.0 / spread;
  f.valid = true;
  return f;
}

LocalFit Fit(
    const std::vector<double>& t, const std::vector<Eigen::Vector3d>& y, int b, int e, int k) {
  return e - b >= 5 ? FitCubic(t, y, b, e, k) : FitLine(t, y, b, e);
}

}  // namespace

LocalSlopes EstimateLocalSlopes(const std::vector<double>& t,
                                const std::vector<Eigen::Vector3d>& y,
                                SampleRange range,
                                double min_half_window_s,
                                double max_half_window_s,
                                double noise_floor) {
  LocalSlopes out;
  const int n = range.size();
  out.slope.assign(std::max(0, n), Eigen::Vector3d::Zero());
  out.variance.assign(std::max(0, n), noise_floor);
  if (n < 3) return out;
  const double period = (t[range.end - 1] - t[range.begin]) / (n - 1);
  // The half-widths in samples, widest first, down to min_half_window_s or
  // 2 samples (5 in the window, the fewest a cubic leaves a residual with).
  std::vector<int> widths;
  for (double h = max_half_window_s;; h *= 0.5) {
    const int m = std::max(2, static_cast<int>(std::lround(h / period)));
    if (widths.empty() || m < widths.back()) widths.push_back(m);
    if (m == 2 || h * 0.5 < min_half_window_s * (1.0 - 1e-9)) break;
  }
  const double accept = 2.0 * noise_floor;
  for (int k = range.begin; k < range.end; ++k) {
    LocalFit best;
    int m = widths.back();
    for (int w : widths) {
      const LocalFit centred =
          Fit(t, y, std::max(range.begin, k - w), std::min(range.end, k + w + 1), k);
      if (w == widths.back() || (centred.valid && centred.residual_variance <= accept)) {
        m = w;
        best = centred;
        break;
      }
    }
    // Only a centred fit that the noise does not explain can straddle a
    // kink or a step: then the one-sided fits are tried.
    if (!best.valid || best.residual_variance > accept) {
      const LocalFit left = Fit(t, y, std::max(range.begin, k - 2 * m), k + 1, k);
      const LocalFit right = Fit(t, y, k, std::min(range.end, k + 2 * m + 1), k);
      const LocalFit* side = &left;
      if (!left.valid || (right.valid && right.residual_variance < left.residual_variance)) {
        side = &right;
      }
      if (side->valid && (!best.valid || side->residual_variance < 0.25 * best.residual_variance)) {
        best = *side;
      }
    }
    if (!best.valid) continue;
    out.slope[k - range.begin] = best.slope;
    out.variance[k - range.begin] =
        std::max(best.residual_variance, noise_floor) * best.variance_factor;
  }
  return out;
}

}  // namespace pemcal
