#include "framework/stationary.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "framework/config.h"

namespace pemcal {

namespace {

// Largest per-axis standard deviation of v over windows centred at each
// sample, from prefix sums (O(N)). Windows are clipped at the part's ends.
std::vector<double> WindowedSpread(const std::vector<Eigen::Vector3d>& v,
                                   const SampleRange& r,
                                   int half,
                                   std::vector<Eigen::Vector3d>* means) {
  const int n = r.size();
  std::vector<Eigen::Vector3d> s1(n + 1, Eigen::Vector3d::Zero()),
      s2(n + 1, Eigen::Vector3d::Zero());
  // Subtracting the first sample keeps the prefix sums well conditioned.
  const Eigen::Vector3d ref = v[r.begin];
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d d = v[r.begin + i] - ref;
    s1[i + 1] = s1[i] + d;
    s2[i + 1] = s2[i] + d.cwiseProduct(d);
  }
  std::vector<double> out(n);
  means->resize(n);
  for (int i = 0; i < n; ++i) {
    const int lo = std::max(0, i - half), hi = std::min(n, i + half + 1);
    const double m = hi - lo;
    const Eigen::Vector3d mean = (s1[hi] - s1[lo]) / m;
    const Eigen::Vector3d var = ((s2[hi] - s2[lo]) / m - mean.cwiseProduct(mean)).cwiseMax(0.0);
    out[i] = std::sqrt(var.maxCoeff() * m / std::max(1.0, m - 1.0));
    (*means)[i] = mean + ref;
  }
  return out;
}

// The windowed test above accepts a window whose spread is within 3x the
// quietest one and whose mean rate is within that threshold of the rest
// rate: loose enough for a slow turn (0.1 rad/s starting from zero, with a
// random rate of 0.05 rad/s, as in the Huang-Hendeby-Skog simulation) to
// leave "rests" of 0.5-1 s where the sensor still turns at 0.01-0.02 rad/s.
// Pooled, they made Sigma_g 3-4 times too large and moved the start of
// b_g; held, they put a false zero rotation into the filter. A true rest is
// the same sensor at the same rate as the reference rest (the one holding
// the quietest window), so on each gyroscope axis a segment's mean rate must
// lie within 4 s.d. of a difference of two means, plus a creep allowance of
// 0.5 deg/s (a 1 s rest held at that rate is off by 0.5 deg). The allowance
// is set by the bundled real logs, whose rests differ from their reference
// by up to 0.34 deg/s beyond the noise (bias drift: Xsens 0.15, imucal
// 0.34, MPU-9150 at most 0.05 deg/s); every one of their rests is kept. The
// spread is not tested: a real gyroscope's spread at rest changes with the
// pose by up to 3.5x the chi-square 0.999 bound (MPU-9150).
constexpr double kCreepRadps = 0.5 * M_PI / 180.0;

void DropInconsistentRests(const Sequence& seq,
                           const SampleRange& part,
                           int quietest,
                           const StationaryOptions& options,
                           StationaryResult* result) {
  std::vector<SampleRange>& segments = result->segments;
  if (segments.size() < 2) return;
  const int q = part.begin + quietest;
  // The segment holding the quietest window, or else the longest one.
  std::size_t ref = 0;
  for (std::size_t s = 1; s < segments.size(); ++s) {
    if (segments[s].size() > segments[ref].size()) ref = s;
  }
  for (std::size_t s = 0; s < segments.size(); ++s) {
    if (segments[s].begin <= q && q < segments[s].end) ref = s;
  }
  Eigen::Vector3d mean_ref;
  Eigen::Matrix3d cov_ref;
  MeanAndCovariance(seq.gyro, segments[ref], &mean_ref, &cov_ref);
  const int n_ref = segments[ref].size();
  // A quarter of the detector's floor for a quantised gyroscope (zero spread).
  const Eigen::Vector3d sd_ref =
      cov_ref.diagonal().cwiseSqrt().cwiseMax(options.gyro_floor_radps / 4);
  std::vector<SampleRange> kept;
  for (std::size_t s = 0; s < segments.size(); ++s) {
    const SampleRange& r = segments[s];
    bool ok = true;
    if (s != ref) {
      Eigen::Vector3d mean;
      Eigen::Matrix3d unused;
      MeanAndCovariance(seq.gyro, r, &mean, &unused);
      const double mean_sd = std::sqrt(1.0 / r.size() + 1.0 / n_ref);
      for (int i = 0; i < 3 && ok; ++i) {
        ok = std::abs(mean[i] - mean_ref[i]) <= 4.0 * sd_ref[i] * mean_sd + kCreepRadps;
      }
    }
    if (ok) {
      kept.push_back(r);
    } else {
      std::fill(result->at_rest.begin() + (r.begin - part.begin),
                result->at_rest.begin() + (r.end - part.begin),
                0);
    }
  }
  segments = std::move(kept);
}

// Per-axis median and robust s.d. (1.4826 MAD, at least `floor`) of v over r.
void RobustCentre(const std::vector<Eigen::Vector3d>& v,
                  const SampleRange& r,
                  double floor,
                  Eigen::Vector3d* median,
                  Eigen::Vector3d* sd) {
  std::vector<double> x(r.size());
  for (int i = 0; i < 3; ++i) {
    for (int k = r.begin; k < r.end; ++k) x[k - r.begin] = v[k][i];
    std::nth_element(x.begin(), x.begin() + x.size() / 2, x.end());
    (*median)[i] = x[x.size() / 2];
    for (int k = r.begin; k < r.end; ++k) x[k - r.begin] = std::abs(v[k][i] - (*median)[i]);
    std::nth_element(x.begin(), x.begin() + x.size() / 2, x.end());
    (*sd)[i] = std::max(1.4826 * x[x.size() / 2], floor);
  }
}

// Takes the knocks out of the rests (see the header): inside every segment,
// each run of samples beyond half of knock_sigma robust s.d. of the
// segment's median (on any axis of either sensor) that reaches knock_sigma
// somewhere is a knock with its ringing; the segments are split around
// them (pieces shorter than min_len / 4 are no rest).
void RemoveKnocks(const Sequence& seq,
                  const SampleRange& part,
                  const StationaryOptions& options,
                  int min_len,
                  StationaryResult* result) {
  std::vector<SampleRange> kept;
  for (const SampleRange& r : result->segments) {
    Eigen::Vector3d ma, sa, mg, sg;
    RobustCentre(seq.acc, r, options.acc_floor_mps2 / 4, &ma, &sa);
    RobustCentre(seq.gyro, r, options.gyro_floor_radps / 4, &mg, &sg);
    std::vector<double> deviation(r.size());
    for (int k = r.begin; k < r.end; ++k) {
      deviation[k - r.begin] =
          std::max(((seq.acc[k] - ma).cwiseAbs().cwiseQuotient(sa)).maxCoeff(),
                   ((seq.gyro[k] - mg).cwiseAbs().cwiseQuotient(sg)).maxCoeff());
    }
    std::vector<char> knock(r.size(), 0);
    for (int i = 0; i < r.size();) {
      int j = i;
      while (j < r.size() && deviation[j] > 0.5 * options.knock_sigma) ++j;
      if (std::any_of(deviation.begin() + i, deviation.begin() + j, [&](double d) {
            return d > options.knock_sigma;
          })) {
        std::fill(knock.begin() + i, knock.begin() + j, 1);
      }
      i = std::max(j, i + 1);
    }
    int begin = r.begin;
    for (int k = r.begin; k <= r.end; ++k) {
      if (k < r.end && !knock[k - r.begin]) continue;
      if (k < r.end) {
        result->knocks.push_back(k);
        result->at_rest[k - part.begin] = 0;
      }
      // A piece of a rest is still a rest (the parent passed the detector),
      // kept down to a quarter of the shortest rest: shorter pieces are
      // mostly the ringing between knocks, and their means too noisy to
      // tell a pose.
      if (k - begin >= std::max(2, min_len / 4)) {
        kept.push_back({begin, k});
      } else {
        std::fill(result->at_rest.begin() + (begin - part.begin),
                  result->at_rest.begin() + (k - part.begin),
                  0);
      }
      begin = k + 1;
    }
  }
  result->segments = std::move(kept);
}

}  // namespace

StationaryResult DetectStationary(const Sequence& seq,
                                  const SampleRange& part,
                                  const StationaryOptions& options) {
  StationaryResult result;
  const int n = part.size();
  result.at_rest.assign(n, 0);
  if (n < 3) return result;
  double period = 0.0;
  {
    std::vector<double> dts;
    for (int k = part.begin + 1; k < part.end; ++k) dts.push_back(seq.t[k] - seq.t[k - 1]);
    std::nth_element(dts.begin(), dts.begin() + dts.size() / 2, dts.end());
    period = dts[dts.size() / 2];
  }
  const int half = std::max(1, static_cast<int>(std::lround(0.5 * options.window_s / period)));
  std::vector<Eigen::Vector3d> mg, ma;
  const std::vector<double> sg = WindowedSpread(seq.gyro, part, half, &mg);
  const std::vector<double> sa = WindowedSpread(seq.acc, part, half, &ma);
  // The quietest window among those that are not clipped by the part's ends.
  double min_g = std::numeric_limits<double>::infinity(), min_a = min_g;
  int quietest = 0;
  for (int i = 0; i < n; ++i) {
    if (n > 2 * half + 1 && (i < half || i >= n - half)) continue;
    if (sg[i] < min_g) quietest = i;
    min_g = std::min(min_g, sg[i]);
    min_a = std::min(min_a, sa[i]);
  }
  result.gyro_threshold = std::max(options.threshold_factor * min_g, options.gyro_floor_radps);
  result.acc_threshold = std::max(options.threshold_factor * min_a, options.acc_floor_mps2);
  // A turn at constant rate has no rate variance: the window's mean rate must
  // also be within the threshold of the rest rate (the bias), taken as the
  // smallest mean rate among the quiet windows.
  Eigen::Vector3d rest_rate = mg[quietest];
  for (int i = 0; i < n; ++i) {
    if (sg[i] <= result.gyro_threshold && sa[i] <= result.acc_threshold &&
        mg[i].norm() < rest_rate.norm()) {
      rest_rate = mg[i];
    }
  }
  for (int i = 0; i < n; ++i) {
    result.at_rest[i] = sg[i] <= result.gyro_threshold && sa[i] <= result.acc_threshold &&
                        (mg[i] - rest_rate).cwiseAbs().maxCoeff() <= result.gyro_threshold;
  }
  // A rest centre's window is quiet as a whole, but its edge samples may
  // belong to the start or end of a motion that the windowed spread did not
  // resolve. Grow each run of centres by up to the window's half-width, one
  // sample at a time, while the sample lies within 4 s.d. of the run's own
  // mean on every axis of both sensors.
  std::vector<char> centres = result.at_rest;
  std::fill(result.at_rest.begin(), result.at_rest.end(), 0);
  auto consistent = [&](int k,
                        const Eigen::Vector3d& mg0,
                        const Eigen::Vector3d& sg0,
                        const Eigen::Vector3d& ma0,
                        const Eigen::Vector3d& sa0) {
    const int s = part.begin + k;
    return ((seq.gyro[s] - mg0).cwiseAbs() - 4.0 * sg0).maxCoeff() <= 0.0 &&
           ((seq.acc[s] - ma0).cwiseAbs() - 4.0 * sa0).maxCoeff() <= 0.0;
  };
  int previous_end = 0;
  for (int i = 0; i < n;) {
    if (!centres[i]) {
      ++i;
      continue;
    }
    int j = i;
    while (j < n && centres[j]) ++j;
    Eigen::Vector3d mg0, ma0;
    Eigen::Matrix3d cg, ca;
    MeanAndCovariance(seq.gyro, {part.begin + i, part.begin + j}, &mg0, &cg);
    MeanAndCovariance(seq.acc, {part.begin + i, part.begin + j}, &ma0, &ca);
    // Spread floors keep a noise-free (simulated) rest from rejecting itself.
    const Eigen::Vector3d sg0 = cg.diagonal().cwiseSqrt().cwiseMax(options.gyro_floor_radps / 4);
    const Eigen::Vector3d sa0 = ca.diagonal().cwiseSqrt().cwiseMax(options.acc_floor_mps2 / 4);
    int lo = i, hi = j;
    while (lo > std::max(previous_end, i - half) && consistent(lo - 1, mg0, sg0, ma0, sa0)) --lo;
    while (hi < std::min(n, j + half) && consistent(hi, mg0, sg0, ma0, sa0)) ++hi;
    std::fill(result.at_rest.begin() + lo, result.at_rest.begin() + hi, 1);
    previous_end = hi;
    i = j;
  }
  const int min_len = std::max(2, static_cast<int>(std::lround(options.min_duration_s / period)));
  for (int i = 0; i < n;) {
    if (!result.at_rest[i]) {
      ++i;
      continue;
    }
    int j = i;
    while (j < n && result.at_rest[j]) ++j;
    if (j - i >= min_len) {
      result.segments.push_back({part.begin + i, part.begin + j});
    } else {
      std::fill(result.at_rest.begin() + i, result.at_rest.begin() + j, 0);
    }
    i = j;
  }
  if (options.knock_sigma > 0.0) RemoveKnocks(seq, part, options, min_len, &result);
  if (options.consistency_check) DropInconsistentRests(seq, part, quietest, options, &result);
  return result;
}

void MeanAndCovariance(const std::vector<Eigen::Vector3d>& v,
                       const SampleRange& range,
                       Eigen::Vector3d* mean,
                       Eigen::Matrix3d* covariance) {
  Eigen::Vector3d m = Eigen::Vector3d::Zero();
  for (int k = range.begin; k < range.end; ++k) m += v[k];
  m /= std::max(1, range.size());
  Eigen::Matrix3d c = Eigen::Matrix3d::Zero();
  for (int k = range.begin; k < range.end; ++k) c += (v[k] - m) * (v[k] - m).transpose();
  c /= std::max(1, range.size() - 1);
  *mean = m;
  *covariance = c;
}

void PooledMeanAndCovariance(const std::vector<Eigen::Vector3d>& v,
                             const std::vector<SampleRange>& ranges,
                             Eigen::Vector3d* mean,
                             Eigen::Matrix3d* covariance) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  int n = 0, dof = 0;
  for (const auto& r : ranges) {
    Eigen::Vector3d m;
    Eigen::Matrix3d c;
    MeanAndCovariance(v, r, &m, &c);
    sum += m * r.size();
    n += r.size();
    scatter += c * std::max(0, r.size() - 1);
    dof += std::max(0, r.size() - 1);
  }
  *mean = sum / std::max(1, n);
  *covariance = scatter / std::max(1, dof);
}

}  // namespace pemcal

namespace pemcal {

StationaryOptions ParseStationaryOptions(const ConfigNode& st) {
  StationaryOptions o;
  o.window_s = st.GetDouble("window_s", o.window_s, 0.02, 60.0);
  o.threshold_factor = st.GetDouble("threshold_factor", o.threshold_factor, 1.0, 100.0);
  o.min_duration_s = st.GetDouble("min_duration_s", o.min_duration_s, 0.05, 3600.0);
  o.consistency_check = st.GetBool("consistency_check", o.consistency_check);
  o.knock_sigma = st.GetDouble("knock_sigma", o.knock_sigma, 0.0, 1e6);
  if (o.knock_sigma > 0.0 && o.knock_sigma < 4.0) {
    st.AddError("knock_sigma", "must be 0 (off) or at least 4 (robust standard deviations)");
  }
  return o;
}

}  // namespace pemcal
