#include "framework/local_slope.h"

#include <algorithm>
#include <cmath>

namespace pemcal {

namespace {

struct LineFit {
  Eigen::Vector3d slope = Eigen::Vector3d::Zero();
  double residual_variance = 0.0;  ///< mean over the components
  double spread = 0.0;             ///< sum (t_i - tbar)^2, s^2
  bool valid = false;
};

// Least-squares line through samples [b, e), with times taken relative to
// the window's mean so that long logs lose no precision.
LineFit FitLine(const std::vector<double>& t, const std::vector<Eigen::Vector3d>& y, int b,
                int e) {
  LineFit f;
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
  Eigen::Vector3d sty = Eigen::Vector3d::Zero();
  for (int i = b; i < e; ++i) {
    const double dt = t[i] - t_mean;
    f.spread += dt * dt;
    sty += dt * (y[i] - y_mean);
  }
  if (!(f.spread > 0.0)) return f;
  f.slope = sty / f.spread;
  double rss = 0.0;
  for (int i = b; i < e; ++i) {
    rss += (y[i] - y_mean - f.slope * (t[i] - t_mean)).squaredNorm();
  }
  f.residual_variance = rss / (3.0 * (n - 2));
  f.valid = true;
  return f;
}

}  // namespace

LocalSlopes EstimateLocalSlopes(const std::vector<double>& t,
                                const std::vector<Eigen::Vector3d>& y, SampleRange range,
                                double min_half_window_s, double max_half_window_s,
                                double noise_floor) {
  LocalSlopes out;
  const int n = range.size();
  out.slope.assign(std::max(0, n), Eigen::Vector3d::Zero());
  out.variance.assign(std::max(0, n), noise_floor);
  if (n < 3) return out;
  const double period = (t[range.end - 1] - t[range.begin]) / (n - 1);
  // The half-widths in samples, widest first.
  std::vector<int> widths;
  for (double h = max_half_window_s; h >= min_half_window_s * (1.0 - 1e-9); h *= 0.5) {
    const int m = std::max(2, static_cast<int>(std::lround(h / period)));
    if (widths.empty() || m < widths.back()) widths.push_back(m);
    if (m == 2) break;
  }
  if (widths.empty()) widths.push_back(2);
  for (int k = range.begin; k < range.end; ++k) {
    int m = widths.back();
    LineFit best;
    for (int w : widths) {
      const LineFit centred = FitLine(t, y, std::max(range.begin, k - w), std::min(range.end, k + w + 1));
      if (w == widths.back() || (centred.valid && centred.residual_variance <= 2.0 * noise_floor)) {
        m = w;
        best = centred;
        break;
      }
    }
    const LineFit left = FitLine(t, y, std::max(range.begin, k - 2 * m), k + 1);
    const LineFit right = FitLine(t, y, k, std::min(range.end, k + 2 * m + 1));
    const LineFit* side = &left;
    if (!left.valid || (right.valid && right.residual_variance < left.residual_variance)) {
      side = &right;
    }
    if (side->valid && (!best.valid || side->residual_variance < 0.25 * best.residual_variance)) {
      best = *side;
    }
    if (!best.valid) continue;
    out.slope[k - range.begin] = best.slope;
    out.variance[k - range.begin] = std::max(best.residual_variance, noise_floor) / best.spread;
  }
  return out;
}

}  // namespace pemcal
