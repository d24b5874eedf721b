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

#include <utility>
#include <vector>

#include <Eigen/Cholesky>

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
  RobustWeightSink(int channel, NominalNoise nominal, const std::vector<double>& old_scale,
                   const RobustOptions& options, std::vector<double>* scale)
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
    const double d2 = llt.info() == Eigen::Success ? inn.e.dot(llt.solve(inn.e))
                                                   : inn.mahalanobis2 * old_scale;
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
RobustWeightSink<M, NominalNoise> MakeRobustWeightSink(int channel, NominalNoise nominal,
                                                       const std::vector<double>& old_scale,
                                                       const RobustOptions& options,
                                                       std::vector<double>* scale) {
  return RobustWeightSink<M, NominalNoise>(channel, std::move(nominal), old_scale, options, scale);
}

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_ROBUST_WEIGHT_SINK_H_
