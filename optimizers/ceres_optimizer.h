// The Ceres backend: ceres::GradientProblemSolver (line search) on the
// exact cost of an Objective.
//
// The prediction-error cost has a log det S term, so it is not a sum of
// squares: the objective is wrapped as a ceres::FirstOrderFunction (cost and
// exact gradient; Evaluate returning false tells Ceres the point is outside
// the domain and the line search backs off) and minimised with LBFGS, BFGS,
// nonlinear conjugate gradients or steepest descent. The Fisher curvature is
// not used.
//
// Options are Ceres's own, by Ceres's names; they are checked with
// GradientProblemSolver::Options::IsValid when the YAML is read and again
// before solving (Ceres's message is passed on). Ceres stays quiet:
// logging_type is SILENT, minimizer_progress_to_stdout false, and glog's
// minimum level is ERROR while Ceres runs (Ceres 2.1 logs some warnings
// regardless of logging_type; the previous level is restored afterwards).
// The iteration log comes from an IterationCallback and goes to set_log().
//
// Termination: CONVERGENCE and USER_SUCCESS end the run; NO_CONVERGENCE ->
// kMaxIterations; FAILURE, USER_FAILURE -> kNumericalFailure. Then
// CertifyConvergence (optimizers/optimizer.h) evaluates the gradient and
// Fisher information at the returned point: kConverged only when the scaled
// gradient is below scaled_gradient_tolerance, else a Ceres CONVERGENCE is
// kStalled. (Ceres's own gradient_tolerance is its max-norm test, which
// only stops the solver.) An exception
// thrown by the objective is caught in the wrapper (which then refuses every
// further point), the iteration callback aborts the solve, and Minimize
// returns kNumericalFailure quoting the exception; nothing is rethrown.
// *x always holds the last accepted iterate (update_state_every_iteration),
// also after a failure.
//
// Summary: `iterations` and `records` are Ceres's minimizer iterations
// (iteration 0, the start, is printed but not recorded).
//
// YAML (section `optimizer`, name: ceres):
//   line_search_direction: LBFGS    # LBFGS | BFGS | NONLINEAR_CONJUGATE_GRADIENT
//                                   # | STEEPEST_DESCENT
//   line_search_type: WOLFE         # WOLFE | ARMIJO (Ceres needs WOLFE for
//                                   # BFGS and LBFGS)
//   max_num_iterations: 200
//   function_tolerance: 1e-12       # |delta cost| <= tol |cost|
//   gradient_tolerance: 1e-10       # max-norm of the gradient
//   parameter_tolerance: 1e-10      # |step| <= tol (|x| + tol)
//   max_lbfgs_rank: 20
//   scaled_gradient_tolerance: 1e-3 # the common convergence test (optimizer.h)
#ifndef PEMCAL_OPTIMIZERS_CERES_OPTIMIZER_H_
#define PEMCAL_OPTIMIZERS_CERES_OPTIMIZER_H_

#include <string>
#include <vector>

#include "optimizers/optimizer.h"

namespace pemcal {

struct CeresOptions {
  std::string line_search_direction = "LBFGS";  ///< Ceres LineSearchDirectionType name
  std::string line_search_type = "WOLFE";       ///< Ceres LineSearchType name
  int max_num_iterations = 200;
  double function_tolerance = 1e-12;
  double gradient_tolerance = 1e-10;
  double parameter_tolerance = 1e-10;
  int max_lbfgs_rank = 20;
  double scaled_gradient_tolerance = kDefaultScaledGradientTolerance;

  static CeresOptions FromConfig(const ConfigNode& section);
  /// Empty when valid; else the problem (unknown names or Ceres's IsValid message).
  std::string Validate() const;
};

/// Ceres's names of the line search directions and types.
std::vector<std::string> CeresLineSearchDirectionNames();
std::vector<std::string> CeresLineSearchTypeNames();

class CeresOptimizer : public Optimizer {
 public:
  explicit CeresOptimizer(CeresOptions options = {}) : options_(std::move(options)) {}
  std::string name() const override { return "ceres"; }
  /// Summary::optimizer reads "ceres(DIRECTION/TYPE)".
  Summary Minimize(const Objective& objective, Eigen::VectorXd* x) const override;

 private:
  CeresOptions options_;
};

}  // namespace pemcal

#endif  // PEMCAL_OPTIMIZERS_CERES_OPTIMIZER_H_
