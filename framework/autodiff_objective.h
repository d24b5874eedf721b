// Cost -> Objective by forward-mode automatic differentiation (Dual<N>,
// framework/dual.h).
//
// The only place where the templated model world meets the double-only
// optimizer world. Cost is any type with
//   template <typename T, class Sink> bool Evaluate(const T* theta, T* V, Sink&) const;
//   int NumParameters() const;
// (PredictionErrorCost<Definition> is one). One dual-number pass gives V, its
// gradient and, through FisherSink, the Fisher information; another with
// ScoreSink gives the outer product of the per-sample scores.
//
// Lanes: the free parameters are split into chunks of at most 36 lanes with
// AVX2, 16 without (PlanLanes, framework/lockstep_gram.h; framework/simd.h),
// one dual-number pass per chunk, because a pass costs a constant plus a
// part linear in its lanes only up to that width (beyond it, several times
// more per lane). The passes run side
// by side, on as many threads as SetThreads allows, and their lanes meet in
// the Fisher and score sums sample by sample (framework/lockstep_gram.h).
// Every output is the same bits for any split and thread count. The chunk
// width is compile time, one of {6, 12, 16, 24, 36}.
#ifndef PEMCAL_FRAMEWORK_AUTODIFF_OBJECTIVE_H_
#define PEMCAL_FRAMEWORK_AUTODIFF_OBJECTIVE_H_

#include <algorithm>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

#include "framework/dual.h"
#include "framework/error.h"
#include "framework/fisher_sink.h"
#include "framework/lockstep_gram.h"
#include "framework/objective.h"
#include "framework/parameter_layout.h"
#include "framework/prediction_error_cost.h"
#include "framework/score_sink.h"

namespace pemcal {

/// Largest number of free parameters the autodiff objective takes: six
/// passes of 16 lanes (without AVX2; three of 36 with it). The largest model
/// configuration (accelerometer, gyroscope and magnetometer with every block
/// free) has 52.
inline constexpr int kMaxAutoDiffParameters = 96;

template <class Cost>
class AutoDiffObjective : public Objective {
 public:
  /// Throws Error when more than kMaxAutoDiffParameters parameters are free:
  /// a configuration this objective cannot serve is refused when it is
  /// built, rather than answered "outside the domain" at every point.
  AutoDiffObjective(std::shared_ptr<const Cost> cost, ParameterLayout layout)
      : cost_(std::move(cost)), layout_(std::move(layout)), free_(layout_.FreeIndices()) {
    if (NumParameters() > kMaxAutoDiffParameters) {
      throw Error(std::to_string(NumParameters()) +
                  " free parameters; the automatic "
                  "differentiation supports at most " +
                  std::to_string(kMaxAutoDiffParameters) + "; free fewer blocks (model.free)");
    }
  }

  int NumParameters() const override { return static_cast<int>(free_.size()); }
  std::vector<int> StepGroups() const override { return layout_.FreeEntryGroups(); }
  const ParameterLayout& layout() const { return layout_; }

  bool Evaluate(const Eigen::VectorXd& x,
                double* cost,
                Eigen::VectorXd* gradient,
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
    Eigen::VectorXd g;
    Eigen::MatrixXd F;
    const LanePlan plan = PlanLanes(NumParameters(), threads_);
    const bool ok = WithLaneWidth(plan, [&](auto width) {
      return EvaluateLanes<decltype(width)::value>(theta, plan, cost, &g, fisher ? &F : nullptr);
    });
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

  /// One dual-number pass with ScoreSink (framework/score_sink.h); the memory of
  /// Evaluate is neither used nor changed.
  bool ScoreOuterProduct(const Eigen::VectorXd& x, Eigen::MatrixXd* J) const override {
    const Eigen::VectorXd theta = layout_.Expand(x);
    const LanePlan plan = PlanLanes(NumParameters(), threads_);
    return WithLaneWidth(
        plan, [&](auto width) { return ScoreLanes<decltype(width)::value>(theta, plan, J); });
  }

  void ForgetCache() const override { memo_valid_ = false; }

  /// Passes on up to `threads` threads at once (see the file comment); the
  /// results are the same bits for any thread count.
  void SetThreads(int threads) override { threads_ = std::max(1, threads); }

 private:
  // Calls f(std::integral_constant<int, N>()) with the plan's lane width N
  // and returns its result. f is instantiated once per width;
  // PEMCAL_EXTERN_AUTODIFF (below) lists the same widths for explicit
  // instantiation.
  template <class F>
  static bool WithLaneWidth(const LanePlan& plan, F&& f) {
    switch (plan.width) {
      case 6:
        return f(std::integral_constant<int, 6>());
      case 12:
        return f(std::integral_constant<int, 12>());
      case 16:
        return f(std::integral_constant<int, 16>());
      case 24:
        return f(std::integral_constant<int, 24>());
      case 36:
        return f(std::integral_constant<int, 36>());
      default:
        return false;
    }
  }

  // theta as dual numbers with lane j seeded on free parameter first + j,
  // j < count.
  template <int N>
  std::vector<Dual<N>> SeedLanes(const Eigen::VectorXd& theta, int first, int count) const {
    using J = Dual<N>;
    std::vector<J> th(theta.size());
    for (int i = 0; i < theta.size(); ++i) th[i] = J(theta[i]);
    for (int j = 0; j < count; ++j) th[free_[first + j]].v[j] = 1.0;
    return th;
  }

  // One pass at lane width N (defined below the class, not inline, so that
  // a model can instantiate each width in a translation unit of its own:
  // PEMCAL_AUTODIFF_LANES).
  template <int N>
  bool EvaluateLanes(const Eigen::VectorXd& theta,
                     const LanePlan& plan,
                     double* cost,
                     Eigen::VectorXd* gradient,
                     Eigen::MatrixXd* fisher) const;
  template <int N>
  bool ScoreLanes(const Eigen::VectorXd& theta, const LanePlan& plan, Eigen::MatrixXd* J) const;

  std::shared_ptr<const Cost> cost_;
  ParameterLayout layout_;
  std::vector<int> free_;
  int threads_ = 1;
  // The last evaluation with the Fisher information (see Evaluate).
  mutable bool memo_valid_ = false;
  mutable Eigen::VectorXd memo_x_, memo_gradient_;
  mutable double memo_cost_ = 0.0;
  mutable Eigen::MatrixXd memo_fisher_;
};

template <class Cost>
template <int N>
bool AutoDiffObjective<Cost>::EvaluateLanes(const Eigen::VectorXd& theta,
                                            const LanePlan& plan,
                                            double* cost,
                                            Eigen::VectorXd* gradient,
                                            Eigen::MatrixXd* fisher) const {
  const int n = NumParameters();
  // Every pass computes the same value of V; each writes its own lanes of
  // the gradient (disjoint entries, so the workers never share one).
  double value = 0.0;
  Eigen::VectorXd g(n);
  auto pass = [&](int c, auto& sink) {
    std::vector<Dual<N>> th = SeedLanes<N>(theta, plan.first[c], plan.count[c]);
    Dual<N> V;
    if (!cost_->Evaluate(th.data(), &V, sink)) return false;
    if (c == 0) value = V.a;
    g.segment(plan.first[c], plan.count[c]) = V.v.head(plan.count[c]);
    return true;
  };
  // Without the Fisher information no lanes meet: the gram has no columns.
  LockstepGram gram(fisher ? n : 0, plan.chunks(), threads_);
  const bool ok = gram.Run(plan.first, plan.count, [&](int c, LockstepGram::Writer* out) {
    if (fisher) {
      FisherSink<N> sink(out);
      return pass(c, sink);
    }
    NullSink sink;
    return pass(c, sink);
  });
  if (!ok) return false;
  *cost = value;
  if (gradient) *gradient = std::move(g);
  if (fisher) *fisher = gram.Sum();
  return true;
}

template <class Cost>
template <int N>
bool AutoDiffObjective<Cost>::ScoreLanes(const Eigen::VectorXd& theta,
                                         const LanePlan& plan,
                                         Eigen::MatrixXd* J) const {
  LockstepGram gram(NumParameters(), plan.chunks(), threads_);
  const bool ok = gram.Run(plan.first, plan.count, [&](int c, LockstepGram::Writer* out) {
    std::vector<Dual<N>> th = SeedLanes<N>(theta, plan.first[c], plan.count[c]);
    Dual<N> V;
    ScoreSink<N> sink(out);
    return cost_->Evaluate(th.data(), &V, sink);
  });
  if (!ok) return false;
  *J = gram.Sum();
  return true;
}

}  // namespace pemcal

// Explicit instantiation, so that the dual-number passes of a model's cost
// (its slowest code to compile) are compiled once, in the model's library,
// and in parallel: a header declares
//   PEMCAL_EXTERN_AUTODIFF(MyCost)
// at global scope, and the model's .cc files instantiate, one or more widths
// each,
//   PEMCAL_AUTODIFF_CLASS(MyCost)        // in exactly one of them
//   PEMCAL_AUTODIFF_LANES(MyCost, 12, )  // every width of WithLaneWidth: 6, 12, 16, 24, 36
#define PEMCAL_AUTODIFF_LANES(Cost, N, prefix)                                                    \
  prefix template bool pemcal::AutoDiffObjective<Cost>::EvaluateLanes<N>(const Eigen::VectorXd&,  \
                                                                         const pemcal::LanePlan&, \
                                                                         double*,                 \
                                                                         Eigen::VectorXd*,        \
                                                                         Eigen::MatrixXd*) const; \
  prefix template bool pemcal::AutoDiffObjective<Cost>::ScoreLanes<N>(                            \
      const Eigen::VectorXd&, const pemcal::LanePlan&, Eigen::MatrixXd*) const;
#define PEMCAL_AUTODIFF_CLASS(Cost) template class pemcal::AutoDiffObjective<Cost>;
#define PEMCAL_EXTERN_AUTODIFF(Cost)                     \
  extern template class pemcal::AutoDiffObjective<Cost>; \
  PEMCAL_AUTODIFF_LANES(Cost, 6, extern)                 \
  PEMCAL_AUTODIFF_LANES(Cost, 12, extern)                \
  PEMCAL_AUTODIFF_LANES(Cost, 16, extern)                \
  PEMCAL_AUTODIFF_LANES(Cost, 24, extern)                \
  PEMCAL_AUTODIFF_LANES(Cost, 36, extern)

#endif  // PEMCAL_FRAMEWORK_AUTODIFF_OBJECTIVE_H_
