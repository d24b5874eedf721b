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
    // The last evaluation with the Fisher information is remembered: an
    // optimizer ends at a point where it has evaluated it, and the
    // uncertainty step then asks for the same point again (a whole filter
    // pass on a long log).
    if (fisher && memo_valid_ && x.size() == memo_x_.size() && x == memo_x_) {
      *cost = memo_cost_;
      if (gradient) *gradient = memo_gradient_;
      *fisher = memo_fisher_;
      return true;
    }
    Count(gradient != nullptr, fisher != nullptr);
    const Eigen::VectorXd theta = layout_.Expand(x);
    if (!gradient && !fisher) {
      NullSink sink;
      return cost_->Evaluate(theta.data(), cost, sink);
    }
    const int n = NumParameters();
    Eigen::VectorXd g;
    Eigen::MatrixXd F;
    bool ok = false;
    if (n <= 6) {
      ok = EvaluateJet<6>(theta, cost, &g, fisher ? &F : nullptr);
    } else if (n <= 12) {
      ok = EvaluateJet<12>(theta, cost, &g, fisher ? &F : nullptr);
    } else if (n <= 16) {
      ok = EvaluateJet<16>(theta, cost, &g, fisher ? &F : nullptr);
    } else if (n <= 24) {
      ok = EvaluateJet<24>(theta, cost, &g, fisher ? &F : nullptr);
    } else if (n <= 32) {
      ok = EvaluateJet<32>(theta, cost, &g, fisher ? &F : nullptr);
    } else if (n <= kMaxAutoDiffParameters) {
      ok = EvaluateJet<kMaxAutoDiffParameters>(theta, cost, &g, fisher ? &F : nullptr);
    }  // else: callers check NumParameters() against kMaxAutoDiffParameters
    if (!ok) return false;
    if (gradient) *gradient = g;
    if (fisher) {
      *fisher = F;
      memo_valid_ = true;
      memo_x_ = x;
      memo_cost_ = *cost;
      memo_gradient_ = std::move(g);
      memo_fisher_ = std::move(F);
    }
    return true;
  }

  void ForgetCache() const override { memo_valid_ = false; }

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
  // The last evaluation with the Fisher information (see Evaluate).
  mutable bool memo_valid_ = false;
  mutable Eigen::VectorXd memo_x_, memo_gradient_;
  mutable double memo_cost_ = 0.0;
  mutable Eigen::MatrixXd memo_fisher_;
};

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_AUTODIFF_OBJECTIVE_H_
