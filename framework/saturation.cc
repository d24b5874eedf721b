#include "framework/saturation.h"

#include <Eigen/QR>
#include <algorithm>
#include <cmath>

#include "framework/config.h"
#include "framework/stationary.h"

namespace pemcal {

int Saturation::count() const {
  return static_cast<int>(std::count(clipped.begin(), clipped.end(), 1));
}

Saturation DetectSaturation(const std::vector<Vec3<double>>& values,
                            const std::vector<SampleRange>& rests,
                            const SaturationOptions& options) {
  Saturation out;
  const int n = static_cast<int>(values.size());
  out.clipped.assign(n, 0);
  if (options.min_run <= 0 || rests.empty() || n == 0) return out;
  // The rest readings' range and pooled noise s.d., per axis.
  Eigen::Vector3d rest_low = Eigen::Vector3d::Constant(INFINITY);
  Eigen::Vector3d rest_high = Eigen::Vector3d::Constant(-INFINITY);
  for (const SampleRange& r : rests) {
    for (int k = r.begin; k < r.end; ++k) {
      rest_low = rest_low.cwiseMin(values[k]);
      rest_high = rest_high.cwiseMax(values[k]);
    }
  }
  Eigen::Vector3d mean;
  Eigen::Matrix3d cov;
  PooledMeanAndCovariance(values, rests, &mean, &cov);
  for (int axis = 0; axis < 3; ++axis) {
    // A held value is evidence of a clip only where the noise makes one
    // rare: not on an axis whose rests hold a value for min_run samples
    // (a noise-free log, or a resolution far coarser than the noise).
    int longest_at_rest = 0;
    for (const SampleRange& r : rests) {
      for (int k = r.begin, run = 0; k < r.end; ++k) {
        run = k > r.begin && values[k][axis] == values[k - 1][axis] ? run + 1 : 1;
        longest_at_rest = std::max(longest_at_rest, run);
      }
    }
    if (longest_at_rest >= options.min_run) continue;
    const double margin = options.min_sigma * std::sqrt(std::max(cov(axis, axis), 0.0));
    double high = -INFINITY, low = INFINITY;
    for (const Vec3<double>& v : values) {
      high = std::max(high, v[axis]);
      low = std::min(low, v[axis]);
    }
    for (const double level : {high, low}) {
      const bool outside =
          level == high ? level > rest_high[axis] + margin : level < rest_low[axis] - margin;
      if (!outside || (level == low && low == high)) continue;
      ClipLevel c;
      c.axis = axis;
      c.level = level;
      int longest = 0;
      for (int k = 0; k < n;) {
        if (values[k][axis] != level) {
          ++k;
          continue;
        }
        int e = k;
        while (e < n && values[e][axis] == level) ++e;
        longest = std::max(longest, e - k);
        if (c.runs++ == 0) c.first = k;
        c.samples += e - k;
        k = e;
      }
      if (longest < options.min_run) continue;
      for (int k = 0; k < n; ++k) out.clipped[k] |= values[k][axis] == level;
      out.levels.push_back(c);
    }
  }
  return out;
}

// The smallest error s.d. of a repaired value, as a share of the level: the
// sensor was at or beyond the level even where the parabola stays inside it.
constexpr double kMinRepairError = 0.05;
// The largest repaired magnitude, as a multiple of the level.
constexpr double kMaxRepair = 2.0;

RepairedValues RepairClipped(const std::vector<double>& t,
                             const std::vector<Vec3<double>>& values,
                             const Saturation& saturation) {
  RepairedValues out;
  out.values = values;
  const int n = static_cast<int>(values.size());
  out.error_sd.assign(n, Eigen::Vector3d::Zero());
  for (const ClipLevel& c : saturation.levels) {
    const int a = c.axis;
    const double sign = c.level > 0.0 ? 1.0 : -1.0;
    auto clipped_here = [&](int k) { return values[k][a] == c.level; };
    // A neighbour must not read a clip level of this axis (either sign).
    auto usable = [&](int k) {
      for (const ClipLevel& o : saturation.levels) {
        if (o.axis == a && values[k][a] == o.level) return false;
      }
      return true;
    };
    for (int b = 0; b < n;) {
      if (!clipped_here(b)) {
        ++b;
        continue;
      }
      int e = b;
      while (e < n && clipped_here(e)) ++e;
      std::vector<int> left, right;
      for (int k = b - 1; k >= 0 && usable(k) && left.size() < kRepairNeighbours; --k) {
        left.push_back(k);
      }
      for (int k = e; k < n && usable(k) && right.size() < kRepairNeighbours; ++k) {
        right.push_back(k);
      }
      bool repaired = false;
      if (left.size() >= 2 && right.size() >= 2) {
        // v = p0 + p1 s + p2 s^2, s = t - t_mid, by least squares.
        const double mid = 0.5 * (t[b] + t[e - 1]);
        std::vector<int> fit_samples = left;
        fit_samples.insert(fit_samples.end(), right.begin(), right.end());
        Eigen::MatrixXd X(fit_samples.size(), 3);
        Eigen::VectorXd y(fit_samples.size());
        for (std::size_t i = 0; i < fit_samples.size(); ++i) {
          const double s = t[fit_samples[i]] - mid;
          X.row(i) << 1.0, s, s * s;
          y[i] = values[fit_samples[i]][a];
        }
        // Two shapes bracket a smooth hand turn's top: a parabola in the
        // value (below a raised cosine's top, whose fourth-order term is
        // positive) and one in its logarithm (a Gaussian, above it); the
        // repair is their mean and its s.d. half their difference. On raised
        // cosine turns clipped at 55-87 % of their peak the mean leaves under
        // 4 % of the lost area (tests/framework/saturation_test.cc), each
        // shape alone 30-110 %.
        const Eigen::Vector3d p = X.colPivHouseholderQr().solve(y);
        bool positive = true;
        for (int i = 0; i < y.size(); ++i) positive = positive && sign * y[i] > 0.0;
        Eigen::Vector3d q = Eigen::Vector3d::Constant(NAN);
        if (positive) {
          Eigen::VectorXd log_y(y.size());
          for (int i = 0; i < y.size(); ++i) log_y[i] = std::log(sign * y[i]);
          q = X.colPivHouseholderQr().solve(log_y);
        }
        if (p.allFinite()) {
          // Magnitudes between the level and kMaxRepair times it (a fit of
          // shoulders that do not bend over, e.g. a rate still rising when
          // the log ends its run, would otherwise grow without bound).
          const double low = std::abs(c.level), high = kMaxRepair * low;
          auto clamp = [&](double v) { return std::min(std::max(v, low), high); };
          for (int k = b; k < e; ++k) {
            const double s = t[k] - mid;
            const double parabola = clamp(sign * (p[0] + p[1] * s + p[2] * s * s));
            const double gaussian =
                q.allFinite() ? clamp(std::exp(q[0] + q[1] * s + q[2] * s * s)) : parabola;
            out.values[k][a] = sign * 0.5 * (parabola + gaussian);
            out.error_sd[k][a] = 0.5 * std::abs(parabola - gaussian) + kMinRepairError * low;
          }
          repaired = true;
        }
      }
      if (!repaired) {
        for (int k = b; k < e; ++k) out.error_sd[k][a] = std::abs(c.level);
      }
      b = e;
    }
  }
  return out;
}

SaturationOptions ParseSaturationOptions(const ConfigNode& section) {
  SaturationOptions o;
  o.min_run = section.GetInt("min_run", o.min_run, 0, 1000000);
  if (o.min_run == 1 || o.min_run == 2) {
    section.AddError("min_run",
                     "must be 0 (off) or at least 3 (a smooth peak's top can repeat in 2 "
                     "samples)");
  }
  o.min_sigma = section.GetDouble("min_sigma", o.min_sigma, 1.0, 1e6);
  return o;
}

}  // namespace pemcal
