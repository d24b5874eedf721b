#include "optimizers/frozen_weights.h"

#include <algorithm>
#include <cmath>
#include <ostream>
#include <string>

namespace pemcal {

FrozenWeightsSummary MinimizeWithFrozenWeights(CalibrationProblem& problem,
                                               const Optimizer& optimizer,
                                               const Objective& objective,
                                               Eigen::VectorXd* x,
                                               std::ostream* log) {
  FrozenWeightsSummary out;
  problem.ResetFrozenWeights();
  objective.ForgetCache();
  const ParameterLayout& layout = problem.layout();
  const int max_outer = problem.MaxOuterIterations();
  Summary total;
  for (int outer = 0;; ++outer) {
    const Summary s = optimizer.Minimize(objective, x);
    if (outer == 0) {
      total = s;
    } else {
      const int iterations = total.iterations + s.iterations;
      const double wall = total.wall_time_s + s.wall_time_s;
      EvaluationCounts counts = total.evaluations;
      counts.cost += s.evaluations.cost;
      counts.gradient += s.evaluations.gradient;
      counts.curvature += s.evaluations.curvature;
      const double initial = total.initial_cost;
      std::vector<IterationRecord> records = std::move(total.records);
      records.insert(records.end(), s.records.begin(), s.records.end());
      total = s;
      total.iterations = iterations;
      total.wall_time_s = wall;
      total.evaluations = counts;
      total.initial_cost = initial;  // of the first weights; later costs use other weights
      total.records = std::move(records);
    }
    OuterIterationRecord record;
    record.outer_iteration = outer;
    record.inner_iterations = s.iterations;
    record.cost = s.final_cost;
    if (!s.IsUsable() || outer >= max_outer) {
      // The budget ran out before a refreeze confirmed the weights.
      if (s.IsUsable() && max_outer > 0) out.weights_converged = false;
      out.records.push_back(record);
      break;
    }
    record.max_weight_change = problem.Refreeze(layout.Expand(*x));
    objective.ForgetCache();  // the same x now has another cost
    out.records.push_back(record);
    ++out.outer_iterations;
    if (!std::isfinite(record.max_weight_change)) {
      // The weights could not be recomputed at x: x minimises the cost of
      // the previous weights, which are not confirmed.
      out.weights_converged = false;
      total.termination = TerminationType::kStalled;
      total.message = "the robust weights cannot be recomputed at the estimate";
      break;
    }
    if (log) {
      *log << "outer iteration " << outer << ": cost " << s.final_cost << " after " << s.iterations
           << " iterations; largest weight change " << record.max_weight_change << "\n";
    }
    if (record.max_weight_change <= problem.WeightTolerance()) break;
  }
  if (!out.weights_converged && total.termination == TerminationType::kConverged) {
    // Each inner fit converged, but the weights were still moving: the
    // fixed point of the robust estimate was not reached.
    total.termination = TerminationType::kMaxIterations;
    total.message = "the robust weights still changed after " +
                    std::to_string(out.outer_iterations) +
                    " refreezes (model.robust.max_outer_iterations)";
  }
  out.summary = total;
  return out;
}

bool RefreezeToFixedPoint(CalibrationProblem& problem,
                          const Eigen::VectorXd& theta,
                          double tolerance,
                          int max_refreezes) {
  for (int i = 0; i < max_refreezes; ++i) {
    const double change = problem.RefreezeSmooth(theta);
    if (!std::isfinite(change)) return false;
    if (change <= tolerance) return true;
  }
  return false;
}

bool RefrozenGradientJacobian(CalibrationProblem& problem,
                              const Objective& objective,
                              const Eigen::VectorXd& x,
                              Eigen::MatrixXd* A) {
  const ParameterLayout& layout = problem.layout();
  const int n = static_cast<int>(x.size());
  A->resize(n, n);
  bool ok = true;
  for (int j = 0; j < n && ok; ++j) {
    const double h = 1e-5 * std::max(1.0, std::abs(x[j]));
    Eigen::VectorXd g[2];
    for (int side = 0; side < 2 && ok; ++side) {
      Eigen::VectorXd xs = x;
      xs[j] += side == 0 ? h : -h;
      ok = RefreezeToFixedPoint(problem, layout.Expand(xs));
      objective.ForgetCache();
      double V;
      ok = ok && objective.Evaluate(xs, &V, &g[side], nullptr) && g[side].allFinite();
    }
    if (ok) A->col(j) = (g[0] - g[1]) / (2.0 * h);
  }
  // Back to the weights of the estimate, whatever happened above.
  const bool back = RefreezeToFixedPoint(problem, layout.Expand(x));
  objective.ForgetCache();
  return ok && back;
}

}  // namespace pemcal
