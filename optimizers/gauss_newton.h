// Our own Gauss-Newton (Fisher scoring) backend, as a trust-region method.
//
// Model of the cost around x: m(delta) = V + g^T delta + 1/2 delta^T I delta
// with g the exact gradient and I the Fisher information (the expected
// Hessian; PSD, so m is convex). The step minimises m inside a ball in the
// Fisher-diagonal-scaled norm,
//   || d .* delta || <= Delta,   d_i = sqrt(I_ii) at the current point,
// i.e. Delta is measured in (conditional) standard errors: the region is
// unit-free, and a parameter's step is bounded by how well the data pin it.
// The subproblem is solved exactly (eigen-decomposition of the unit-diagonal
// Fisher matrix, at most 96 x 96, then a 1-D search for the Levenberg
// multiplier that puts the step on the boundary), within the directions
// that the data determine (scaled eigenvalue >= kIdentifiabilityThreshold;
// the others, gauges and what the recording leaves open, are left where
// they are and reported by the identifiability verdict); this is the
// Levenberg-Marquardt step with the multiplier chosen by the radius, not a
// fixed damping schedule.
//
// Why a trust region, not a line search along the Gauss-Newton direction:
// far from the optimum the Fisher information can be a poor model of the
// cost in some blocks (a noise log-s.d. started far below the residuals
// gives a Gauss-Newton step of hundreds in log units); a line search then
// still walks along that direction, while the trust region turns the step
// towards the gradient and bounds it in every block at once. Why not
// dogleg: with n <= 48 the exact subproblem costs microseconds against a
// whole filter pass per trial point, and it handles a singular I (a gauge)
// without special cases.
//
// Acceptance: rho = (actual decrease) / (decrease predicted by m). A trial
// point where the objective cannot be evaluated, or whose cost is not
// finite, is rejected like rho = -inf. rho > 1e-4: accept. rho < 1/4: Delta =
// |step| / 4; rho > 3/4 with the step on the boundary: Delta doubles (at most
// max_trust_radius). The first radius is the first Gauss-Newton step's scaled
// length (initial_trust_radius: 0), or the configured value.
//
// Extension: when an interior step lowered the cost by more than 1.25 times
// the prediction, the cost is flatter along it than the Fisher model (real,
// misspecified logs; noise parameters above their optimum): the step is
// stretched to the minimum of the exact quadratic through V(x), its slope
// and V(x + delta) (at most 16 times), taken when one cost-only evaluation
// confirms the lower cost. Without it such fits converge linearly, by a
// factor of about 0.9 per iteration (Xsens log with the noise free: 50
// iterations and still not converged). The mirror case, two interior steps
// in a row that gave less than 0.7 times the predicted decrease (the cost
// steeper than the model, each step overshooting by the same fraction),
// fits the same quadratic and takes its shorter minimiser.
//
// Split step: the Fisher information has almost no cross terms between the
// parameters of a noise covariance and the others (Objective::StepGroups),
// but far from the optimum the cost has them: residuals that the model
// blocks' step is about to remove are read by the noise blocks as noise,
// and their Fisher-scoring step raises the noise s.d. far above its
// optimum, from where it comes back slowly (the Xsens log with every block
// free: +1.2 in log s.d. after the first step, then 4 iterations to come
// back, 8 in all). So when both parts of a step, a (model) and b (noise),
// are longer than one standard error and the scaled gradient is above 10
// (far from the optimum), the first trial of the iteration fits
// the plane quadratic in (alpha, beta) through V(x), its slopes and three
// cost-only evaluations (x + a, x + b, x + a + b), tries its minimiser in
// [0, 1]^2 with a fourth, and takes the lowest as the trial point (judged
// by the model's prediction there, like any step). It is tried whenever
// both conditions hold, even after it found the full step the lowest:
// stopping then cost imucal's session 4 iterations. Cost-only passes cost
// about a tenth of one with derivatives; on the bundled logs with every
// block free this saves 1-3 iterations (docs/optimizers.md, "The split
// step"; docs/performance.md, "The joint fit on every bundled log").
//
// Evaluations: after a step with rho > 1/2 the next trial point is evaluated
// with the gradient and the Fisher information at once (it will most likely
// be accepted, and then no second pass over the data is spent on it); after
// a rejection, trial points are evaluated for the cost alone until one is
// accepted.
//
// Termination (optimizers/optimizer.h): converged when the scaled gradient
// nu = sqrt(g^T I^-1 g) <= scaled_gradient_tolerance, checked at the start
// and after every accepted step. Otherwise stalled when
//   * max_consecutive_rejections trial points in a row are rejected, or the
//     radius falls below min_trust_radius (no decrease can be found) -
//     unless the decrease still to be had, nu^2 / 2 in the quadratic model,
//     is below the rounding error of the cost (1e-14 |V|): no
//     trial point can then show a decrease, the point is the minimum to the
//     precision V is computed with, and the result is converged (seen on
//     noise-free and badly misfit logs, where |V| reaches 1e11), or
//   * `stall_iterations` accepted steps in a row each lower the cost by at
//     most function_tolerance |V| (progress too small to matter);
// max_iterations when the budget runs out; numerical_failure when the start
// cannot be evaluated, or the gradient and Fisher information cannot be at an
// accepted point.
//
// YAML (section `optimizer`, name: gauss_newton):
//   max_iterations: 100, scaled_gradient_tolerance: 1e-3,
//   initial_trust_radius: 0 (0: the first Gauss-Newton step), max_trust_radius: 1e12,
//   min_trust_radius: 1e-10, max_consecutive_rejections: 30,
//   function_tolerance: 1e-15, stall_iterations: 3
// (the line-search keys of earlier versions are refused with a note).
#ifndef PEMCAL_OPTIMIZERS_GAUSS_NEWTON_H_
#define PEMCAL_OPTIMIZERS_GAUSS_NEWTON_H_

#include <string>

#include "optimizers/optimizer.h"

namespace pemcal {

struct GaussNewtonOptions {
  int max_iterations = 100;
  double scaled_gradient_tolerance = kDefaultScaledGradientTolerance;
  double initial_trust_radius = 0.0;  ///< standard-error units; 0: the first GN step
  double max_trust_radius = 1e12;
  double min_trust_radius = 1e-10;
  int max_consecutive_rejections = 30;
  double function_tolerance = 1e-15;  ///< relative cost decrease counted as no progress
  int stall_iterations = 3;

  /// Reads the section; every rule of Validate() is checked here against
  /// its key, so a bad value is reported before any work.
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

namespace internal {

/// The trust-region subproblem in scaled coordinates: minimise
/// m(p) = c^T p + 1/2 p^T A p over |p| <= radius, A symmetric PSD, within
/// the span of A's eigenvectors whose eigenvalue is at least
/// kIdentifiabilityThreshold (the directions the data determine; A has a
/// unit diagonal). Decomposed once, solved for any radius.
/// Exposed for tests.
class TrustRegionModel {
 public:
  TrustRegionModel(const Eigen::MatrixXd& A, const Eigen::VectorXd& c);
  bool ok() const { return ok_; }
  /// |p| of the unconstrained (Gauss-Newton) minimiser.
  double GaussNewtonLength() const { return gn_length_; }
  /// The minimiser inside the ball; *predicted_decrease = -m(p) >= 0.
  Eigen::VectorXd Step(double radius, double* predicted_decrease, bool* on_boundary) const;

 private:
  double LengthAt(double lambda) const;
  Eigen::MatrixXd vectors_;
  Eigen::VectorXd values_, along_;  // eigenvalues (floored), V^T c
  double gn_length_ = 0.0;
  bool ok_ = false;
};

}  // namespace internal
}  // namespace pemcal

#endif  // PEMCAL_OPTIMIZERS_GAUSS_NEWTON_H_
