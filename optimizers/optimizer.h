// The optimizer interface: minimise an Objective (doubles only) from an
// initial x, and say how it went in a Summary. Backends never include model
// headers; they are created by name from the `optimizer` YAML section.
//
// One stopping rule for every backend (docs/theory.md section 5.4): a run is
// `converged` only when the scaled gradient at the returned x,
//   nu = sqrt(g^T I^-1 g)      (g the gradient, I the Fisher information),
// is at most `scaled_gradient_tolerance` (YAML, every backend; default 1e-3).
// nu is the gradient in standard-error units: the local quadratic model puts
// the optimum nu standard errors (Fisher metric) away from x, so 1e-3 means
// "within a thousandth of a standard error". A backend's own stopping tests
// (cost change, step length, an NLopt or Ceres code) only end the run; the
// status then says what was found: `stalled` when nu is still large.
#ifndef PEMCAL_OPTIMIZERS_OPTIMIZER_H_
#define PEMCAL_OPTIMIZERS_OPTIMIZER_H_

#include <Eigen/Core>
#include <iosfwd>
#include <limits>
#include <string>
#include <vector>

#include "framework/config.h"
#include "framework/identifiability.h"
#include "framework/objective.h"
#include "framework/registry.h"

namespace pemcal {

enum class TerminationType {
  kConverged,      ///< scaled gradient <= tolerance at x
  kMaxIterations,  ///< the iteration or evaluation budget ran out first (reported, not converged)
  kStalled,        ///< no further progress while the scaled gradient is large (reported)
  kNumericalFailure,  ///< the objective could not be evaluated where needed (not usable)
  kInvalidOptions,    ///< the backend rejected its options (not usable)
};

/// "converged", "max_iterations", "stalled", "numerical_failure",
/// "invalid_options": the spellings used in the result YAML.
std::string ToString(TerminationType type);

/// Default of `scaled_gradient_tolerance` (every backend).
inline constexpr double kDefaultScaledGradientTolerance = 1e-3;

/// nu = sqrt(g^T I^-1 g), computed on the unit-diagonal scaling of I over
/// its identifiable directions: eigenvectors with a scaled eigenvalue below
/// kIdentifiabilityThreshold (a gauge, or a direction the recording does not
/// determine) are left out, since no finite number of iterations settles
/// them; the identifiability verdict reports them. NaN when g or I is not
/// finite or their sizes differ.
double ScaledGradient(const Eigen::VectorXd& gradient, const Eigen::MatrixXd& fisher);

/// Reads `scaled_gradient_tolerance` from a backend's section.
double ParseScaledGradientTolerance(const ConfigNode& section);

/// One row of the iteration log.
struct IterationRecord {
  int iteration = 0;
  double cost = 0.0;
  double cost_change = 0.0;                                           ///< previous cost - this cost
  double gradient_norm = 0.0;                                         ///< max-norm
  double scaled_gradient = std::numeric_limits<double>::quiet_NaN();  ///< nu, when known
  double step_norm = 0.0;  ///< 2-norm of the accepted step
  double step_size = 0.0;  ///< line-search step length; gauss_newton: the extension (1: none)
  /// Trust-region backends: actual / predicted cost decrease of the step
  /// and the radius after it (standard-error units). NaN otherwise.
  double ratio = std::numeric_limits<double>::quiet_NaN();
  double trust_radius = std::numeric_limits<double>::quiet_NaN();
  int line_search_evaluations = 0;  ///< objective evaluations of this iteration
  double iteration_time_s = 0.0;
  double total_time_s = 0.0;
};

struct Summary {
  std::string optimizer;
  TerminationType termination = TerminationType::kNumericalFailure;
  std::string message;
  int iterations = 0;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  double gradient_max_norm = 0.0;
  /// nu at the returned x (NaN when it could not be evaluated).
  double scaled_gradient = std::numeric_limits<double>::quiet_NaN();
  double scaled_gradient_tolerance = kDefaultScaledGradientTolerance;
  double wall_time_s = 0.0;
  EvaluationCounts evaluations;
  std::vector<IterationRecord> records;

  /// Whether x holds a point worth reporting (with its status): converged,
  /// or a valid point where the run stopped early.
  bool IsUsable() const {
    return termination == TerminationType::kConverged ||
           termination == TerminationType::kMaxIterations ||
           termination == TerminationType::kStalled;
  }
  bool IsConverged() const { return termination == TerminationType::kConverged; }
  std::string BriefReport() const;
  /// The cost at the start and after each recorded iteration (the result's
  /// cost_per_iteration, the report's convergence figure).
  std::vector<double> CostHistory() const {
    std::vector<double> costs = {initial_cost};
    for (const IterationRecord& r : records) costs.push_back(r.cost);
    return costs;
  }
};

/// The end of every backend's run: evaluates the cost, gradient and Fisher
/// information at *x, stores gradient_max_norm and scaled_gradient, and
/// turns the backend's own verdict into the common status: kConverged when
/// nu <= tolerance (whatever stopped the backend, e.g. its budget);
/// a backend's "converged" with a larger nu becomes kStalled (message says
/// why). Failures stay failures. Returns false when x cannot be evaluated
/// (then kNumericalFailure).
bool CertifyConvergence(const Objective& objective, const Eigen::VectorXd& x, Summary* summary);

/// Prints the iteration table header and rows (Ceres-like), shared by backends.
void PrintIterationHeader(std::ostream& out);
void PrintIterationRow(std::ostream& out, const IterationRecord& r);

class Optimizer {
 public:
  virtual ~Optimizer() = default;
  virtual std::string name() const = 0;
  /// Minimises from *x; leaves the best point found in *x.
  virtual Summary Minimize(const Objective& objective, Eigen::VectorXd* x) const = 0;
  /// Where the iteration log goes (nullptr: nowhere).
  void set_log(std::ostream* log) { log_ = log; }

 protected:
  std::ostream* log_ = nullptr;
};

/// Factories take the `optimizer` YAML section (already holding `name`).
using OptimizerRegistry = Registry<Optimizer, const ConfigNode&>;

}  // namespace pemcal

#endif  // PEMCAL_OPTIMIZERS_OPTIMIZER_H_
