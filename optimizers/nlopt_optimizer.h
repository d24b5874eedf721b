// The NLopt backend: any NLopt algorithm, named as NLopt names it, on the
// exact cost of an Objective.
//
// Gradient-based algorithms (LD_*, GD_*) get the objective's exact gradient;
// derivative-free ones (LN_*, GN_*) ask for the cost alone. The Fisher
// curvature is never used. The algorithms that need a subsidiary optimizer
// (AUGLAG, AUGLAG_EQ, G_MLSL, G_MLSL_LDS) get `local_algorithm` (default
// LD_LBFGS) with the same stopping rules; the other AUGLAG and MLSL variants
// get it only when it is given.
//
// The C callback boundary: NLopt is C, so no exception may unwind through
// it. The callback catches everything, asks NLopt to stop (force_stop) and
// keeps the exception; once nlopt_optimize has returned, Minimize reports a
// failed Summary (kNumericalFailure, the message quotes the exception) and
// does not rethrow. The best point seen so far stays in *x. (Evaluations
// that Minimize makes itself, outside nlopt_optimize, are plain C++ and let
// exceptions propagate.)
//
// Points where Objective::Evaluate returns false get the finite value
//   f_fail = |f_0| + 1e10 (1 + |f_0|)      (f_0: the cost at the start)
// with a zero gradient, rather than +inf or NaN: NLopt's line searches and
// quadratic models then simply back away, and no algorithm sees a
// non-finite number. The count of such points is added to the message.
//
// Summary: `iterations` counts objective evaluations made by NLopt (NLopt
// has no common notion of iteration); Minimize makes one further evaluation
// at the start (cost and gradient, which also rejects an unusable start) and,
// for derivative-free algorithms, one gradient evaluation at the end for
// gradient_max_norm; both are in `evaluations`. `records` has one row per
// evaluation that lowered the best cost so far (iteration = evaluation
// number), and these rows are the iteration log.
//
// Result codes: SUCCESS, STOPVAL, FTOL, XTOL and ROUNDOFF_LIMITED end the
// run; MAXEVAL, MAXTIME -> kMaxIterations; INVALID_ARGS -> kInvalidOptions;
// FAILURE, OUT_OF_MEMORY and a forced stop (an exception in the objective)
// -> kNumericalFailure. Then CertifyConvergence (optimizers/optimizer.h)
// evaluates the gradient and Fisher information at the returned point: the
// status is kConverged only when the scaled gradient is below
// scaled_gradient_tolerance, and an NLopt stop with a larger one is kStalled.
//
// YAML (section `optimizer`, name: nlopt):
//   algorithm: LD_LBFGS          # any NLopt name (LD_SLSQP, LD_MMA, LD_TNEWTON,
//                                # LN_BOBYQA, LN_NELDERMEAD, LN_SBPLX, ...)
//   local_algorithm: LD_LBFGS    # subsidiary algorithm, see above
//   max_evaluations: 2000        # NLopt maxeval (>= 1)
//   max_time_s: 0                # NLopt maxtime in seconds (0: no limit)
//   ftol_rel: 1e-12              # stop when |delta f| < ftol_rel |f| (0: off)
//   ftol_abs: 0                  # stop when |delta f| < ftol_abs (0: off)
//   xtol_rel: 1e-10              # stop when |delta x_i| < xtol_rel |x_i| (0: off)
//   scaled_gradient_tolerance: 1e-3  # the common convergence test (optimizer.h)
//   initial_step: 0              # first step of derivative-free algorithms,
//                                # same for every parameter (0: NLopt's choice)
//   bounds:                      # optional box around the start x_0, one of:
//     relative_box: 0.5          #   x_0,i -+ r max(|x_0,i|, 1)
//     absolute_box: 0.1          #   x_0,i -+ a
// Global algorithms (G*) need `bounds`.
#ifndef PEMCAL_OPTIMIZERS_NLOPT_OPTIMIZER_H_
#define PEMCAL_OPTIMIZERS_NLOPT_OPTIMIZER_H_

#include <string>
#include <vector>

#include "optimizers/optimizer.h"

namespace pemcal {

struct NloptOptions {
  std::string algorithm = "LD_LBFGS";  ///< NLopt's own name, e.g. "LN_BOBYQA"
  std::string local_algorithm;         ///< for AUGLAG/MLSL types ("": default)
  int max_evaluations = 2000;          ///< objective evaluations made by NLopt
  double max_time_s = 0.0;             ///< wall time limit, s (0: none)
  double ftol_rel = 1e-12;             ///< relative cost change (0: off)
  double ftol_abs = 0.0;               ///< absolute cost change (0: off)
  double xtol_rel = 1e-10;             ///< relative parameter change (0: off)
  double initial_step = 0.0;           ///< derivative-free first step (0: NLopt's)
  double scaled_gradient_tolerance = kDefaultScaledGradientTolerance;
  enum class Box { kNone, kRelative, kAbsolute } box = Box::kNone;
  double box_size = 0.0;  ///< r of relative_box or a of absolute_box

  static NloptOptions FromConfig(const ConfigNode& section);
  /// Empty when valid; else a message naming the field, value and rule.
  std::string Validate() const;
};

/// Every algorithm name NLopt knows, in NLopt's order.
std::vector<std::string> NloptAlgorithmNames();
/// Whether NLopt knows `name` (e.g. "LD_LBFGS").
bool IsNloptAlgorithm(const std::string& name);

class NloptOptimizer : public Optimizer {
 public:
  explicit NloptOptimizer(NloptOptions options = {}) : options_(std::move(options)) {}
  std::string name() const override { return "nlopt"; }
  /// Summary::optimizer reads "nlopt(ALGORITHM)".
  Summary Minimize(const Objective& objective, Eigen::VectorXd* x) const override;

 private:
  NloptOptions options_;
};

}  // namespace pemcal

#endif  // PEMCAL_OPTIMIZERS_NLOPT_OPTIMIZER_H_
