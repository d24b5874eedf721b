// Our own Gauss-Newton (Fisher scoring) backend.
//
// Step: Delta = -(I + lambda diag(I))^-1 g, with I the Fisher information
// from the objective (PSD), g the exact gradient. Line search on the exact
// cost: backtracking with the Armijo condition (default) or, with
// `line_search: wolfe`, additionally the weak Wolfe curvature condition
// (bracketing with bisection; needs gradients at trial points). When the
// line search fails, the Levenberg damping lambda grows tenfold and the step
// is recomputed; after an accepted step it shrinks tenfold.
//
// Convergence (any one):
//   Newton decrement  -g^T Delta < decrement_tolerance
//                     (the step's squared length in standard-error units);
//   relative decrease (V_old - V_new) <= function_tolerance * |V_old|;
//   step              |Delta| <= parameter_tolerance * (|x| + parameter_tolerance).
// A failure to decrease a cost that is already flat to rounding is
// "roundoff_limited", a usable outcome.
//
// YAML (section `optimizer`, name: gauss_newton):
//   max_iterations: 50, decrement_tolerance: 1e-10, function_tolerance: 1e-12,
//   parameter_tolerance: 1e-10, line_search: armijo | wolfe,
//   armijo_c1: 1e-4, wolfe_c2: 0.9, max_line_search_evaluations: 30
#ifndef PEMCAL_OPTIMIZERS_GAUSS_NEWTON_H_
#define PEMCAL_OPTIMIZERS_GAUSS_NEWTON_H_

#include <string>

#include "optimizers/optimizer.h"

namespace pemcal {

struct GaussNewtonOptions {
  int max_iterations = 50;
  double decrement_tolerance = 1e-10;
  double function_tolerance = 1e-12;
  double parameter_tolerance = 1e-10;
  bool wolfe = false;
  double armijo_c1 = 1e-4;
  double wolfe_c2 = 0.9;
  int max_line_search_evaluations = 30;

  static GaussNewtonOptions FromConfig(const ConfigNode& section);
  /// Empty when valid; else a message naming the field, value and rule.
  std::string Validate() const;
};

class GaussNewtonOptimizer : public Optimizer {
 public:
  explicit GaussNewtonOptimizer(GaussNewtonOptions options = {}) : options_(options) {}
  std::string name() const override { return "gauss_newton"; }
  Summary Minimize(const Objective& objective, Eigen::VectorXd* x) const override;

 private:
  GaussNewtonOptions options_;
};

}  // namespace pemcal

#endif  // PEMCAL_OPTIMIZERS_GAUSS_NEWTON_H_
