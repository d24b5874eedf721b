// Cost -> Objective by forward-mode automatic differentiation (ceres::Jet).
//
// The only place where the templated model world meets the double-only
// optimizer world. Cost is any type with
//   template <typename T, class Sink> bool Evaluate(const T* theta, T* V, Sink&) const;
//   int NumParameters() const;
// (PredictionErrorCost<Definition> is one). One Jet pass gives V, its
// gradient and, through FisherSink, the Fisher information.
//
// Jet width: compile time, chosen per call as the smallest of
// kJetWidths that holds the free parameters; unused lanes stay zero. One
// filter pass carries all derivatives, which is cheaper than re-running the
// filter per stride of a dynamic-width Jet.
#ifndef PEMCAL_FRAMEWORK_AUTODIFF_OBJECTIVE_H_
#define PEMCAL_FRAMEWORK_AUTODIFF_OBJECTIVE_H_

#include <memory>
#include <vector>

#include <ceres/jet.h>

#include "framework/fisher_sink.h"
#include "framework/objective.h"
#include "framework/parameter_layout.h"
#include "framework/prediction_error_cost.h"

namespace pemcal {

/// Largest number of free parameters the autodiff objective supports.
inline constexpr int kMaxAutoDiffParameters = 48;

template <class Cost>
class AutoDiffObjective : public Objective {
 public:
  AutoDiffObjective(std::shared_ptr<const Cost> cost, ParameterLayout layout)
      : cost_(std::move(cost)), layout_(std::move(layout)), free_(layout_.FreeIndices()) {}

  int NumParameters() const override { return static_cast<int>(free_.size()); }
  const ParameterLayout& layout() const { return layout_; }

  bool Evaluate(const Eigen::VectorXd& x, double* cost, Eigen::VectorXd* gradient,
                Eigen::MatrixXd* fisher) const override {
    Count(gradient != nullptr, fisher != nullptr);
    const Eigen::VectorXd theta = layout_.Expand(x);
    if (!gradient && !fisher) {
      NullSink sink;
      return cost_->Evaluate(theta.data(), cost, sink);
    }
    const int n = NumParameters();
    if (n <= 6) return EvaluateJet<6>(theta, cost, gradient, fisher);
    if (n <= 12) return EvaluateJet<12>(theta, cost, gradient, fisher);
    if (n <= 16) return EvaluateJet<16>(theta, cost, gradient, fisher);
    if (n <= 24) return EvaluateJet<24>(theta, cost, gradient, fisher);
    if (n <= 32) return EvaluateJet<32>(theta, cost, gradient, fisher);
    if (n <= kMaxAutoDiffParameters) {
      return EvaluateJet<kMaxAutoDiffParameters>(theta, cost, gradient, fisher);
    }
    return false;  // callers check NumParameters() against kMaxAutoDiffParameters
  }

 private:
  template <int N>
  bool EvaluateJet(const Eigen::VectorXd& theta, double* cost, Eigen::VectorXd* gradient,
                   Eigen::MatrixXd* fisher) const {
    using J = ceres::Jet<double, N>;
    const int n = NumParameters();
    std::vector<J> th(theta.size());
    for (int i = 0; i < theta.size(); ++i) th[i] = J(theta[i]);
    for (int j = 0; j < n; ++j) th[free_[j]].v[j] = 1.0;
    J V;
    bool ok;
    if (fisher) {
      FisherSink<N> sink;
      ok = cost_->Evaluate(th.data(), &V, sink);
      *fisher = sink.fisher().topLeftCorner(n, n);
    } else {
      NullSink sink;
      ok = cost_->Evaluate(th.data(), &V, sink);
    }
    if (!ok) return false;
    *cost = V.a;
    if (gradient) *gradient = V.v.head(n);
    return true;
  }

  std::shared_ptr<const Cost> cost_;
  ParameterLayout layout_;
  std::vector<int> free_;
};

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_AUTODIFF_OBJECTIVE_H_
