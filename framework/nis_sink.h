// Filter-consistency diagnostics of one measurement model's innovations
// (docs/theory.md section 6.6): the normalised innovation squared
// NIS = e^T S^-1 e, which is chi-square with M degrees of freedom when the
// model and its noise are right, and the whiteness of L^-1 e.
//
// A Sink for PredictionErrorCost (double only): it sees the innovations of
// an M-dimensional measurement model, ignores the auxiliary terms (rest
// likelihoods are not innovations), and keeps the whitened innovations and
// each NIS (O(N) memory: it runs once per calibration, after the fit).
#ifndef PEMCAL_FRAMEWORK_NIS_SINK_H_
#define PEMCAL_FRAMEWORK_NIS_SINK_H_

#include <algorithm>
#include <cmath>
#include <vector>

#include "framework/ekf.h"
#include "framework/model_plugin.h"
#include "framework/statistics.h"

namespace pemcal {

template <int M>
class NisSink {
 public:
  /// The innovations of measurement model (channel) `channel`, of dimension
  /// M; lags min_lag..max_lag (innovations of that channel), every
  /// lag_step-th, enter the whiteness figure.
  explicit NisSink(int channel = 0, int max_lag = 10, int min_lag = 1, int lag_step = 1)
      : channel_(channel),
        min_lag_(std::max(1, min_lag)),
        max_lag_(max_lag),
        lag_step_(std::max(1, lag_step)),
        threshold_(ChiSquareQuantile(0.999, M)) {}

  template <int K>
  void Auxiliary(int, const Innovation<double, K>&) {}
  void operator()(int k, int j, const Innovation<double, M>& inn) {
    if (j != channel_) return;
    samples_.push_back(k);
    nis_.push_back(inn.mahalanobis2);
    sum_ += inn.mahalanobis2;
    ++count_;
    above_ += inn.mahalanobis2 > threshold_;
    whitened_.push_back(inn.whitened);
  }
  template <int K>
  void operator()(int, int, const Innovation<double, K>&) {}  // another channel's

  /// The figures of everything seen so far.
  Diagnostics Summary() const {
    Diagnostics d;
    d.measurement_dim = M;
    d.samples = count_;
    d.mean_nis = count_ ? sum_ / count_ : 0.0;
    d.fraction_above_999 = count_ ? static_cast<double>(above_) / count_ : 0.0;
    d.max_autocorrelation = MaxAutocorrelation();
    d.autocorrelation_bound = count_ ? 3.0 / std::sqrt(static_cast<double>(count_)) : 0.0;
    d.min_lag = min_lag_;
    d.max_lag = max_lag_;
    d.lag_step = lag_step_;
    d.nis_sample = samples_;
    d.nis = nis_;
    return d;
  }

 private:
  // The largest |autocorrelation| of any component at lags min_lag_..max_lag_.
  double MaxAutocorrelation() const {
    const int n = static_cast<int>(whitened_.size());
    Vec<double, M> mean = Vec<double, M>::Zero();
    for (const auto& w : whitened_) mean += w;
    mean /= std::max(1, n);
    double worst = 0.0;
    for (int c = 0; c < M; ++c) {
      double var = 0.0;
      for (const auto& w : whitened_) var += (w[c] - mean[c]) * (w[c] - mean[c]);
      if (var <= 0.0) continue;
      for (int lag = min_lag_; lag <= max_lag_ && lag < n; lag += lag_step_) {
        double acc = 0.0;
        for (int t = 0; t + lag < n; ++t) {
          acc += (whitened_[t][c] - mean[c]) * (whitened_[t + lag][c] - mean[c]);
        }
        worst = std::max(worst, std::abs(acc / var));
      }
    }
    return worst;
  }

  int channel_;
  int min_lag_, max_lag_, lag_step_;
  double threshold_;
  double sum_ = 0.0;
  long count_ = 0, above_ = 0;
  std::vector<Vec<double, M>> whitened_;
  std::vector<int> samples_;
  std::vector<double> nis_;
};

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_NIS_SINK_H_
