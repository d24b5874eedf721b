// Cost -> Objective by forward-mode automatic differentiation (Dual<N>,
// framework/dual.h).
//
// The only place where the templated model world meets the double-only
// optimizer world. Cost is any type with
//   template <typename T, class Sink> bool Evaluate(const T* theta, T* V, Sink&) const;
//   int NumParameters() const;
//   static constexpr int kMeasurementDim;   // size of the filter's innovations
// (PredictionErrorCost<Definition> is one). One dual-number pass gives V, its
// gradient and, through FisherSink, the Fisher information; another with
// ScoreSink gives the outer product of the per-sample scores.
//
// Lane width: compile time, chosen per call as the smallest of
// {6, 12, 16, 24, 36, 48} that holds the free parameters; unused lanes stay
// zero. One filter pass carries all derivatives, which is cheaper than
// re-running the filter per stride of a narrower width. The steps follow the
// configurations people free: 12 (D, b_a), 15 (+ b_g), 21 (+ b_g, G), 33
// (+ the noise blocks), so that few lanes are spent on nothing.
#ifndef PEMCAL_FRAMEWORK_AUTODIFF_OBJECTIVE_H_
#define PEMCAL_FRAMEWORK_AUTODIFF_OBJECTIVE_H_

#include <memory>
#include <string>
#include <type_traits>
#include <vector>

#include "framework/dual.h"

#include "framework/error.h"
#include "framework/fisher_sink.h"
#include "framework/objective.h"
#include "framework/parameter_layout.h"
#include "framework/pipelined_sink.h"
#include "framework/prediction_error_cost.h"
#include "framework/score_sink.h"

namespace pemcal {

/// Largest number of free parameters the autodiff objective supports.
inline constexpr int kMaxAutoDiffParameters = 48;

template <class Cost>
class AutoDiffObjective : public Objective {
 public:
  /// Throws Error when more than kMaxAutoDiffParameters parameters are free:
  /// a configuration this objective cannot serve is refused when it is
  /// built, rather than answered "outside the domain" at every point.
  AutoDiffObjective(std::shared_ptr<const Cost> cost, ParameterLayout layout)
      : cost_(std::move(cost)), layout_(std::move(layout)), free_(layout_.FreeIndices()) {
    if (NumParameters() > kMaxAutoDiffParameters) {
      throw Error(std::to_string(NumParameters()) + " free parameters; the automatic "
                  "differentiation supports at most " + std::to_string(kMaxAutoDiffParameters) +
                  "; free fewer blocks (model.free)");
    }
  }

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
    Eigen::VectorXd g;
    Eigen::MatrixXd F;
    const bool ok = WithLaneWidth([&](auto width) {
      return EvaluateLanes<decltype(width)::value>(theta, cost, &g, fisher ? &F : nullptr);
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
    return WithLaneWidth([&](auto width) {
      return ScoreLanes<decltype(width)::value>(theta, J);
    });
  }

  void ForgetCache() const override { memo_valid_ = false; }

  /// With 2 or more threads and at least kPipelineMinLanes lanes, the
  /// Fisher and score sinks run on a second thread beside the filter
  /// (framework/pipelined_sink.h); the results are the same bits.
  void SetThreads(int threads) override { threads_ = threads; }

  /// Below 24 lanes the sinks cost less than copying the innovations to the
  /// second thread (bench/cost_benchmark, BM_GradientFisherTwoThreads: 1.10
  /// -> 1.26 us per sample at 12 parameters, 5.0 -> 3.2 us at 21).
  static constexpr int kPipelineMinLanes = 24;

 private:
  bool Pipelined(int lanes) const { return threads_ > 1 && lanes >= kPipelineMinLanes; }

  // Calls f(std::integral_constant<int, N>()) with the smallest lane width N
  // (see the file comment) that holds the free parameters and returns its result (false
  // beyond kMaxAutoDiffParameters, which the constructor already refuses).
  // f is instantiated once per width; PEMCAL_EXTERN_AUTODIFF (below) lists
  // the same widths for explicit instantiation.
  template <class F>
  bool WithLaneWidth(F&& f) const {
    const int n = NumParameters();
    if (n <= 6) return f(std::integral_constant<int, 6>());
    if (n <= 12) return f(std::integral_constant<int, 12>());
    if (n <= 16) return f(std::integral_constant<int, 16>());
    if (n <= 24) return f(std::integral_constant<int, 24>());
    if (n <= 36) return f(std::integral_constant<int, 36>());
    if (n <= kMaxAutoDiffParameters) {
      return f(std::integral_constant<int, kMaxAutoDiffParameters>());
    }
    return false;
  }

  // theta as dual numbers with lane j seeded on the j-th free parameter.
  template <int N>
  std::vector<Dual<N>> SeedLanes(const Eigen::VectorXd& theta) const {
    using J = Dual<N>;
    std::vector<J> th(theta.size());
    for (int i = 0; i < theta.size(); ++i) th[i] = J(theta[i]);
    for (int j = 0; j < NumParameters(); ++j) th[free_[j]].v[j] = 1.0;
    return th;
  }

  // One pass at lane width N (defined below the class, not inline, so that
  // a model can instantiate each width in a translation unit of its own:
  // PEMCAL_AUTODIFF_LANES).
  template <int N>
  bool EvaluateLanes(const Eigen::VectorXd& theta, double* cost, Eigen::VectorXd* gradient,
                     Eigen::MatrixXd* fisher) const;
  template <int N>
  bool ScoreLanes(const Eigen::VectorXd& theta, Eigen::MatrixXd* J) const;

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
bool AutoDiffObjective<Cost>::EvaluateLanes(const Eigen::VectorXd& theta, double* cost,
                                            Eigen::VectorXd* gradient,
                                            Eigen::MatrixXd* fisher) const {
  using J = Dual<N>;
  const int n = NumParameters();
  std::vector<J> th = SeedLanes<N>(theta);
  J V;
  bool ok;
  if (fisher) {
    FisherSink<N> sink;
    {
      PipelinedSink<FisherSink<N>, Dual<N>, Cost::kMeasurementDim> pipe(&sink, Pipelined(N));
      ok = cost_->Evaluate(th.data(), &V, pipe);
    }  // the pipeline has passed on every innovation and stopped here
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

template <class Cost>
template <int N>
bool AutoDiffObjective<Cost>::ScoreLanes(const Eigen::VectorXd& theta, Eigen::MatrixXd* J) const {
  const int n = NumParameters();
  std::vector<Dual<N>> th = SeedLanes<N>(theta);
  Dual<N> V;
  ScoreSink<N> sink;
  bool ok;
  {
    PipelinedSink<ScoreSink<N>, Dual<N>, Cost::kMeasurementDim> pipe(&sink, Pipelined(N));
    ok = cost_->Evaluate(th.data(), &V, pipe);
  }
  if (!ok) return false;
  *J = sink.outer_product().topLeftCorner(n, n);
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
//   PEMCAL_AUTODIFF_LANES(MyCost, 12, )  // every width of WithLaneWidth
#define PEMCAL_AUTODIFF_LANES(Cost, N, prefix)                                           \
  prefix template bool pemcal::AutoDiffObjective<Cost>::EvaluateLanes<N>(                \
      const Eigen::VectorXd&, double*, Eigen::VectorXd*, Eigen::MatrixXd*) const;        \
  prefix template bool pemcal::AutoDiffObjective<Cost>::ScoreLanes<N>(const Eigen::VectorXd&, \
                                                                     Eigen::MatrixXd*) const;
#define PEMCAL_AUTODIFF_CLASS(Cost) template class pemcal::AutoDiffObjective<Cost>;
#define PEMCAL_EXTERN_AUTODIFF(Cost)                    \
  extern template class pemcal::AutoDiffObjective<Cost>; \
  PEMCAL_AUTODIFF_LANES(Cost, 6, extern)                 \
  PEMCAL_AUTODIFF_LANES(Cost, 12, extern)                \
  PEMCAL_AUTODIFF_LANES(Cost, 16, extern)                \
  PEMCAL_AUTODIFF_LANES(Cost, 24, extern)                \
  PEMCAL_AUTODIFF_LANES(Cost, 36, extern)                \
  PEMCAL_AUTODIFF_LANES(Cost, 48, extern)

#endif  // PEMCAL_FRAMEWORK_AUTODIFF_OBJECTIVE_H_
