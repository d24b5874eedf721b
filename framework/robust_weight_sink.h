// The weight step of the robust likelihood (framework/robust.h) for one
// measurement model (channel): from a filter run at the current frozen
// weights, each innovation's squared Mahalanobis distance d2 under its
// nominal S (weight 1) gives the new weight w = RobustWeight(d2), stored as
// the noise scale 1 / w of its sample.
//
// The run used R_k / w_old, so S = S_nominal + R_k (1 / w_old - 1); the
// nominal S is recovered by subtracting that term (R_k from the model's
// `nominal(k)`, its noise before any weight). A Sink for
// PredictionErrorCost (double only); the other channels' innovations and
// the auxiliary terms are ignored.
#ifndef PEMCAL_FRAMEWORK_ROBUST_WEIGHT_SINK_H_
#define PEMCAL_FRAMEWORK_ROBUST_WEIGHT_SINK_H_

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include "framework/ekf.h"
#include "framework/robust.h"

namespace pemcal {

/// NominalNoise: callable k -> Mat<double, M, M>, the measurement noise of
/// sample k before the robust weight.
template <int M, class NominalNoise>
class RobustWeightSink {
 public:
  /// old_scale: the noise scales of the run (empty: all 1); *scale (one
  /// entry per sample of the log) receives the new ones.
  RobustWeightSink(int channel,
                   NominalNoise nominal,
                   const std::vector<double>& old_scale,
                   const RobustOptions& options,
                   std::vector<double>* scale)
      : channel_(channel),
        nominal_(std::move(nominal)),
        old_scale_(old_scale),
        options_(options),
        scale_(scale) {}

  void operator()(int k, int j, const Innovation<double, M>& inn) {
    if (j != channel_) return;
    const Mat<double, M, M> R = nominal_(k);
    const double old_scale = old_scale_.empty() ? 1.0 : old_scale_[k];
    const Mat<double, M, M> S_nominal = inn.S - R * (old_scale - 1.0);
    const Eigen::LLT<Mat<double, M, M>> llt(S_nominal);
    const double d2 =
        llt.info() == Eigen::Success ? inn.e.dot(llt.solve(inn.e)) : inn.mahalanobis2 * old_scale;
    (*scale_)[k] = 1.0 / RobustWeight(options_, d2, M);
  }
  template <int K>
  void operator()(int, int, const Innovation<double, K>&) {}  // another channel's
  template <int K>
  void Auxiliary(int, const Innovation<double, K>&) {}

 private:
  int channel_;
  NominalNoise nominal_;
  const std::vector<double>& old_scale_;
  const RobustOptions& options_;
  std::vector<double>* scale_;
};

template <int M, class NominalNoise>
RobustWeightSink<M, NominalNoise> MakeRobustWeightSink(int channel,
                                                       NominalNoise nominal,
                                                       const std::vector<double>& old_scale,
                                                       const RobustOptions& options,
                                                       std::vector<double>* scale) {
  return RobustWeightSink<M, NominalNoise>(channel, std::move(nominal), old_scale, options, scale);
}

/// The weight step for channel `channel` of `cost` at theta: one filter run
/// at the current scales *noise_scale (empty: all 1), then the new scales
/// into *noise_scale (one per sample, n samples). Returns the largest change
/// of a weight w = 1 / scale, or +infinity, leaving the scales as they were,
/// when the filter cannot be run at theta (a change of 0 would read as
/// converged).
template <int M, class Cost, class NominalNoise>
double RefreezeRobustWeights(const Cost& cost,
                             const Eigen::VectorXd& theta,
                             int channel,
                             NominalNoise nominal,
                             const RobustOptions& options,
                             int n,
                             std::vector<double>* noise_scale) {
  std::vector<double> scale(n, 1.0);
  auto sink = MakeRobustWeightSink<M>(channel, std::move(nominal), *noise_scale, options, &scale);
  double v;
  if (!cost.Evaluate(theta.data(), &v, sink)) return std::numeric_limits<double>::infinity();
  if (noise_scale->empty()) noise_scale->assign(n, 1.0);
  double change = 0.0;
  for (int k = 0; k < n; ++k) {
    change = std::max(change, std::abs(1.0 / scale[k] - 1.0 / (*noise_scale)[k]));
    (*noise_scale)[k] = scale[k];
  }
  return change;
}

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_ROBUST_WEIGHT_SINK_H_
