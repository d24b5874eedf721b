// The optimizer interface: minimise an Objective (doubles only) from an
// initial x, and say how it went in a Summary. Backends never include model
// headers; they are created by name from the `optimizer` YAML section.
#ifndef PEMCAL_OPTIMIZERS_OPTIMIZER_H_
#define PEMCAL_OPTIMIZERS_OPTIMIZER_H_

#include <iosfwd>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "framework/config.h"
#include "framework/objective.h"
#include "framework/registry.h"

namespace pemcal {

enum class TerminationType {
  kConverged,         ///< a convergence test passed
  kRoundoffLimited,   ///< no further decrease is resolvable in floating point (usable)
  kMaxIterations,     ///< the iteration or evaluation budget ran out (usable, not converged)
  kNumericalFailure,  ///< the objective could not be evaluated (not usable)
  kInvalidOptions,    ///< the backend rejected its options (not usable)
};

/// "converged", "roundoff_limited", "max_iterations", "numerical_failure",
/// "invalid_options": the spellings used in the result YAML.
std::string ToString(TerminationType type);

/// One row of the iteration log.
struct IterationRecord {
  int iteration = 0;
  double cost = 0.0;
  double cost_change = 0.0;    ///< previous cost - this cost
  double gradient_norm = 0.0;  ///< max-norm
  double step_norm = 0.0;      ///< 2-norm of the accepted step
  double step_size = 0.0;      ///< line-search step length (1 = full step)
  double damping = 0.0;        ///< Levenberg damping lambda, if any
  int line_search_evaluations = 0;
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
  double wall_time_s = 0.0;
  EvaluationCounts evaluations;
  std::vector<IterationRecord> records;

  /// Whether x holds an estimate worth reporting.
  bool IsUsable() const {
    return termination == TerminationType::kConverged ||
           termination == TerminationType::kRoundoffLimited ||
           termination == TerminationType::kMaxIterations;
  }
  std::string BriefReport() const;
};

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
