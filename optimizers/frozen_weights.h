// Minimisation with frozen, theta-dependent weights (framework/robust.h):
//
//   reset the weights; x = argmin V(x | w_0)
//   repeat: w_{i+1} = weights at x; stop if max |w_{i+1} - w_i| <= tolerance
//           x = argmin V(x | w_{i+1}), warm-started at the previous x
//
// Every inner minimisation sees a smooth cost. For a problem without such
// weights (MaxOuterIterations() == 0) this is one Minimize call.
#ifndef PEMCAL_OPTIMIZERS_FROZEN_WEIGHTS_H_
#define PEMCAL_OPTIMIZERS_FROZEN_WEIGHTS_H_

#include <Eigen/Core>
#include <iosfwd>
#include <vector>

#include "framework/model_plugin.h"
#include "optimizers/optimizer.h"

namespace pemcal {

struct OuterIterationRecord {
  int outer_iteration = 0;  ///< 0: the minimisation with the start weights
  int inner_iterations = 0;
  double cost = 0.0;               ///< final cost of that minimisation
  double max_weight_change = 0.0;  ///< of the refreeze that followed it
};

struct FrozenWeightsSummary {
  /// The last inner minimisation's termination, message, costs and gradient;
  /// iterations, evaluations and wall time summed over all of them.
  Summary summary;
  int outer_iterations = 0;       ///< refreezes done
  bool weights_converged = true;  ///< the last refreeze changed no weight beyond the tolerance
  std::vector<OuterIterationRecord> records;
};

/// Minimises `objective` (made by `problem`) from *x (free parameters) with
/// refrozen weights; leaves the estimate in *x. Stops early when an inner
/// minimisation is not usable. The status is the last inner minimisation's,
/// except: weights still changing when max_outer_iterations ran out ->
/// kMaxIterations; weights that cannot be recomputed (Refreeze returns a
/// non-finite change) -> kStalled.
FrozenWeightsSummary MinimizeWithFrozenWeights(CalibrationProblem& problem,
                                               const Optimizer& optimizer,
                                               const Objective& objective,
                                               Eigen::VectorXd* x,
                                               std::ostream* log);

/// Refreezes the smooth weights (CalibrationProblem::RefreezeSmooth) at theta
/// until none moves by more than `tolerance`, at most `max_refreezes` times:
/// the weights w*(theta) the outer iteration would settle to. False when
/// they do not settle or cannot be recomputed.
bool RefreezeToFixedPoint(CalibrationProblem& problem,
                          const Eigen::VectorXd& theta,
                          double tolerance = 1e-10,
                          int max_refreezes = 100);

/// The bread of a frozen-weights estimate for its sandwich covariance
/// (docs/theory.md section 5.6). The estimate solves
///   g(x) = grad V(x | w*(x)) = 0,
/// so its covariance is A^-1 J A^-T with A = dg/dx, which includes the
/// derivative of the weights, dV/dw dw*/dx; the Fisher information at frozen
/// weights is only the first part, and is too large for Student-t and Huber
/// weights (they fall as an innovation grows). A by central differences of g
/// with the smooth weights refrozen to their fixed point at each point: 2n
/// gradients and refreezes. h = 1e-5 max(1, |x_j|): O(h^2) truncation, and a
/// weight error of 1e-10 moves a column by about 1e-10 / h = 1e-5 of itself.
/// The weights are refrozen at x again afterwards. A is not symmetric (about
/// 6 % on robust fits): use GeneralSandwich (framework/sandwich.h). False when a gradient cannot be
/// evaluated or the weights do not settle.
bool RefrozenGradientJacobian(CalibrationProblem& problem,
                              const Objective& objective,
                              const Eigen::VectorXd& x,
                              Eigen::MatrixXd* A);

}  // namespace pemcal

#endif  // PEMCAL_OPTIMIZERS_FROZEN_WEIGHTS_H_
