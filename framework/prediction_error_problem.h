// The part of a CalibrationProblem that every prediction-error model shares:
// the layout, the objective (dual numbers or central differences over the
// one PredictionErrorCost<Definition>) and the filter-consistency
// diagnostics of its innovations (channel 0), and a report of every block.
// A model plugin derives from it and adds what is its own: its report,
// advice, and frozen weights if it has any (kept in its definition, which
// the objectives share, so that a refreeze reaches them).
//
// Definition is a PredictionErrorCost definition (framework/
// prediction_error_cost.h); the problem shares it with the objectives it
// makes, so a change of its frozen weights reaches them (Refreeze).
#ifndef PEMCAL_FRAMEWORK_PREDICTION_ERROR_PROBLEM_H_
#define PEMCAL_FRAMEWORK_PREDICTION_ERROR_PROBLEM_H_

#include <functional>
#include <memory>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "framework/autodiff_objective.h"
#include "framework/model_fit.h"
#include "framework/model_plugin.h"
#include "framework/nis_sink.h"
#include "framework/numeric_diff_objective.h"
#include "framework/parameter_layout.h"
#include "framework/prediction_error_cost.h"

namespace pemcal {

template <class Definition>
class PredictionErrorProblem : public CalibrationProblem {
 public:
  using Cost = PredictionErrorCost<Definition>;

  PredictionErrorProblem(std::shared_ptr<Definition> definition, ParameterLayout layout)
      : definition_(std::move(definition)),
        cost_(std::make_shared<Cost>(definition_)),
        layout_(std::move(layout)) {}

  const ParameterLayout& layout() const override { return layout_; }

  std::unique_ptr<Objective> MakeObjective(DerivativeMethod method) const override {
    if (filter_) return filter_->MakeObjective(method);
    if (method == DerivativeMethod::kNumeric) {
      return std::make_unique<NumericDiffObjective<Cost>>(cost_, layout_);
    }
    return std::make_unique<AutoDiffObjective<Cost>>(cost_, layout_);
  }

  /// NIS and whiteness of the filter's innovations at theta (NisSink), of
  /// channel 0 / of every channel (one value-only pass each); only
  /// measurement_dim is set when the filter cannot be run there. Channel j
  /// is named ChannelName(j).
  Diagnostics Diagnose(const Eigen::VectorXd& theta) const override {
    return filter_ ? filter_->Diagnose(theta) : DiagnoseChannel<0>(theta);
  }
  std::vector<Diagnostics> DiagnoseChannels(const Eigen::VectorXd& theta) const override {
    return filter_ ? filter_->DiagnoseChannels(theta)
                   : DiagnoseAll(theta, std::make_index_sequence<Cost::kNumChannels>());
  }
  /// The name of channel j in the result and on stderr.
  virtual std::string ChannelName(int j) const {
    return j == 0 ? "accelerometer" : "channel " + std::to_string(j);
  }

  // --- Frozen weights (framework/robust.h, optimizers/frozen_weights.h) ---
  // Off unless the plugin calls SetFrozenWeights. The weights themselves
  // live in the definition, which the objectives share.
  int MaxOuterIterations() const override {
    return weights_.refreeze ? weights_.max_outer_iterations : 0;
  }
  double WeightTolerance() const override { return weights_.tolerance; }
  void ResetFrozenWeights() override {
    if (weights_.reset) weights_.reset();
  }
  double Refreeze(const Eigen::VectorXd& theta) override {
    return weights_.refreeze ? weights_.refreeze(theta, false) : 0.0;
  }
  double RefreezeSmooth(const Eigen::VectorXd& theta) override {
    return weights_.refreeze ? weights_.refreeze(theta, true) : 0.0;
  }
  bool HasSmoothWeights() const override { return MaxOuterIterations() > 0 && weights_.smooth; }

  /// Every parameter block at theta, as it is stored; a plugin overrides this
  /// to report derived quantities instead (a covariance for its Cholesky
  /// parameters, an initial orientation).
  std::vector<NamedValue> Report(const Eigen::VectorXd& theta) const override {
    std::vector<NamedValue> out;
    for (const ParameterBlock& b : layout_.blocks()) {
      out.push_back({b.name, b.rows, b.cols, theta.segment(b.offset, b.size())});
    }
    return out;
  }

 protected:
  /// How a plugin's frozen weights are refrozen: at most max_outer_iterations
  /// minimisations, until no weight changes by more than tolerance;
  /// refreeze(theta, smooth_only) recomputes them at theta and returns the
  /// largest change (+infinity when it cannot; smooth_only: hold the
  /// discrete ones, e.g. a motion mask); reset() restores their start.
  struct FrozenWeights {
    int max_outer_iterations = 0;
    double tolerance = 0.0;
    std::function<double(const Eigen::VectorXd&, bool)> refreeze;
    std::function<void()> reset;
    /// Some weights vary smoothly with theta (CalibrationProblem::HasSmoothWeights).
    bool smooth = true;
  };
  void SetFrozenWeights(FrozenWeights weights) { weights_ = std::move(weights); }
  /// Another filter over the same set-up runs the objective and the
  /// diagnostics instead of this definition's (a model with more states,
  /// e.g. the body's acceleration of models/imu/body_motion.h, when its
  /// blocks are free); the plugin keeps its report, advice and weights.
  void SetFilterProblem(std::unique_ptr<CalibrationProblem> problem) {
    filter_ = std::move(problem);
  }
  /// The problem set by SetFilterProblem (nullptr: none).
  const CalibrationProblem* filter_problem() const { return filter_.get(); }
  /// The log's sampling period (s), which sets the whiteness figure's lags
  /// (framework/model_fit.h, WhitenessLags); unknown (0): lags 1..10.
  void SetSamplePeriod(double period) { sample_period_ = period; }

  Definition& definition() const { return *definition_; }
  const Cost& cost() const { return *cost_; }

 private:
  template <std::size_t J>
  Diagnostics DiagnoseChannel(const Eigen::VectorXd& theta) const {
    constexpr int M = std::tuple_element_t<J, internal::ChannelTuple<Definition>>::kMeasDim;
    const LagWindow lags = WhitenessLags(sample_period_);
    NisSink<M> sink(static_cast<int>(J), lags.max_lag, lags.min_lag, lags.step);
    double v;
    Diagnostics d;
    if (cost_->Evaluate(theta.data(), &v, sink)) {
      d = sink.Summary();
    } else {
      d.measurement_dim = M;
    }
    d.channel = ChannelName(static_cast<int>(J));
    return d;
  }
  template <std::size_t... J>
  std::vector<Diagnostics> DiagnoseAll(const Eigen::VectorXd& theta,
                                       std::index_sequence<J...>) const {
    return {DiagnoseChannel<J>(theta)...};
  }

  std::shared_ptr<Definition> definition_;
  std::shared_ptr<Cost> cost_;
  ParameterLayout layout_;
  FrozenWeights weights_;
  double sample_period_ = 0.0;
  std::unique_ptr<CalibrationProblem> filter_;
};

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_PREDICTION_ERROR_PROBLEM_H_
