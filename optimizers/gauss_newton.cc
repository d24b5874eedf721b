#include "optimizers/gauss_newton.h"

#include <chrono>
#include <cmath>
#include <limits>
#include <ostream>

#include <Eigen/Cholesky>

namespace pemcal {

GaussNewtonOptions GaussNewtonOptions::FromConfig(const ConfigNode& s) {
  GaussNewtonOptions o;
  s.Accept("name");
  o.max_iterations = s.GetInt("max_iterations", o.max_iterations, 0, 100000);
  o.decrement_tolerance = s.GetDouble("decrement_tolerance", o.decrement_tolerance, 0.0, 1e6);
  o.function_tolerance = s.GetDouble("function_tolerance", o.function_tolerance, 0.0, 1.0);
  o.parameter_tolerance = s.GetDouble("parameter_tolerance", o.parameter_tolerance, 0.0, 1.0);
  o.wolfe = s.GetChoice("line_search", "armijo", {"armijo", "wolfe"}) == "wolfe";
  o.armijo_c1 = s.GetDouble("armijo_c1", o.armijo_c1, 1e-12, 0.5);
  o.wolfe_c2 = s.GetDouble("wolfe_c2", o.wolfe_c2, 1e-6, 1.0);
  o.max_line_search_evaluations =
      s.GetInt("max_line_search_evaluations", o.max_line_search_evaluations, 1, 1000);
  if (o.wolfe && o.wolfe_c2 <= o.armijo_c1) {
    s.AddError("wolfe_c2", "must be larger than armijo_c1 (0 < c1 < c2 < 1)");
  }
  return o;
}

std::string GaussNewtonOptions::Validate() const {
  if (max_iterations < 0) return "max_iterations must be >= 0";
  if (!(armijo_c1 > 0.0 && armijo_c1 < 0.5)) return "armijo_c1 must lie in (0, 0.5)";
  if (wolfe && !(wolfe_c2 > armijo_c1 && wolfe_c2 < 1.0)) {
    return "wolfe_c2 must lie in (armijo_c1, 1)";
  }
  return "";
}

namespace {

using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

// Solves (I + lambda diag(I) + ridge) delta = -g; false if not PD.
bool DampedStep(const Eigen::MatrixXd& fisher, const Eigen::VectorXd& g, double lambda,
                Eigen::VectorXd* delta) {
  Eigen::MatrixXd A = fisher;
  const double scale = std::max(fisher.diagonal().maxCoeff(), 1e-300);
  for (int i = 0; i < A.rows(); ++i) {
    A(i, i) += lambda * std::max(fisher(i, i), 1e-12 * scale) + 1e-14 * scale;
  }
  Eigen::LLT<Eigen::MatrixXd> llt(A);
  if (llt.info() != Eigen::Success) return false;
  *delta = -llt.solve(g);
  return delta->allFinite();
}

}  // namespace

Summary GaussNewtonOptimizer::Minimize(const Objective& objective, Eigen::VectorXd* x) const {
  const auto start = Clock::now();
  Summary summary;
  summary.optimizer = name();
  objective.ResetCounts();
  const std::string invalid = options_.Validate();
  if (!invalid.empty()) {
    summary.termination = TerminationType::kInvalidOptions;
    summary.message = invalid;
    return summary;
  }
  double cost;
  Eigen::VectorXd g;
  Eigen::MatrixXd fisher;
  if (!objective.HasCurvature()) {
    summary.termination = TerminationType::kInvalidOptions;
    summary.message = "the objective provides no curvature";
    return summary;
  }
  if (!objective.Evaluate(*x, &cost, &g, &fisher)) {
    summary.termination = TerminationType::kNumericalFailure;
    summary.message = "the cost cannot be evaluated at the initial parameters";
    summary.evaluations = objective.counts();
    return summary;
  }
  summary.initial_cost = summary.final_cost = cost;
  if (log_) {
    PrintIterationHeader(*log_);
    IterationRecord r0;
    r0.cost = cost;
    r0.gradient_norm = g.lpNorm<Eigen::Infinity>();
    r0.total_time_s = Seconds(start, Clock::now());
    PrintIterationRow(*log_, r0);
  }
  double lambda = 0.0;
  // Speculation: a Gauss-Newton step near the optimum is accepted at full
  // length, so its first trial point is evaluated with the gradient and the
  // Fisher information at once; when it is accepted that evaluation serves
  // the next iteration and no cost-only pass is spent on it. After a rejected
  // full step the line search goes back to cost-only trials until a full
  // step is accepted again.
  bool speculate = true;
  summary.termination = TerminationType::kMaxIterations;
  summary.message = "reached max_iterations";
  for (int it = 1; it <= options_.max_iterations; ++it) {
    const auto iter_start = Clock::now();
    IterationRecord rec;
    rec.iteration = it;
    Eigen::VectorXd delta, x_new;
    double cost_new = cost, alpha = 0.0;
    bool accepted = false, converged = false;
    int ls_evals = 0;
    Eigen::VectorXd g_new;
    Eigen::MatrixXd fisher_new;
    bool have_derivatives_at_new = false;
    while (!accepted) {
      if (!DampedStep(fisher, g, lambda, &delta)) {
        lambda = std::max(1e-6, 10.0 * lambda);
        if (lambda > 1e12) break;
        continue;
      }
      const double slope = g.dot(delta);
      if (-slope < options_.decrement_tolerance) {
        converged = true;
        summary.message = "Newton decrement below decrement_tolerance";
        break;
      }
      // Backtracking line search on the exact cost.
      double lo = 0.0, hi = std::numeric_limits<double>::infinity();
      alpha = 1.0;
      for (int e = 0; e < options_.max_line_search_evaluations; ++e) {
        x_new = *x + alpha * delta;
        ++ls_evals;
        double c;
        const bool want_grad = options_.wolfe;
        Eigen::VectorXd gt;
        const bool speculative = speculate && e == 0;
        const bool ok = speculative
                            ? objective.Evaluate(x_new, &c, &gt, &fisher_new)
                            : objective.Evaluate(x_new, &c, want_grad ? &gt : nullptr, nullptr);
        speculate = false;  // one speculative trial per iteration at most
        if (!ok || c > cost + options_.armijo_c1 * alpha * slope) {
          hi = alpha;
        } else if (want_grad && gt.dot(delta) < options_.wolfe_c2 * slope) {
          lo = alpha;  // decreased, but the slope is still steep: go further
          cost_new = c;
          if (!std::isfinite(hi)) {
            alpha *= 2.0;
            continue;
          }
        } else {
          cost_new = c;
          accepted = true;
          if (speculative) {
            g_new = gt;
            have_derivatives_at_new = true;
          }
          break;
        }
        alpha = std::isfinite(hi) ? 0.5 * (lo + hi) : 2.0 * alpha;
        if (hi - lo < 1e-12) break;
      }
      if (!accepted && lo > 0.0) {  // Wolfe bracketing ended on an Armijo point
        alpha = lo;
        x_new = *x + alpha * delta;
        accepted = true;
      }
      if (accepted) break;
      // The line search failed. If the predicted decrease is at the level of
      // rounding in the cost, nothing more can be resolved.
      if (-slope < 1e-13 * std::max(1.0, std::abs(cost)) * 1e3) {
        summary.termination = TerminationType::kRoundoffLimited;
        summary.message = "no decrease resolvable in floating point";
        break;
      }
      lambda = std::max(1e-6, 10.0 * lambda);
      if (lambda > 1e12) break;
    }
    if (converged) {
      summary.termination = TerminationType::kConverged;
      break;
    }
    if (!accepted) {
      if (summary.termination != TerminationType::kRoundoffLimited) {
        summary.termination = TerminationType::kRoundoffLimited;
        summary.message = "line search failed even with strong damping";
      }
      break;
    }
    speculate = have_derivatives_at_new;  // the full step was accepted at once
    if (!have_derivatives_at_new &&
        !objective.Evaluate(x_new, &cost_new, &g_new, &fisher_new)) {
      summary.termination = TerminationType::kNumericalFailure;
      summary.message = "the cost cannot be evaluated at an accepted step";
      break;
    }
    const double step_norm = (alpha * delta).norm();
    const double change = cost - cost_new;
    const double x_norm = x->norm();
    *x = x_new;
    const double old_cost = cost;
    cost = cost_new;
    g = g_new;
    fisher = fisher_new;
    rec.cost = cost;
    rec.cost_change = change;
    rec.gradient_norm = g.lpNorm<Eigen::Infinity>();
    rec.step_norm = step_norm;
    rec.step_size = alpha;
    rec.damping = lambda;
    rec.line_search_evaluations = ls_evals;
    rec.iteration_time_s = Seconds(iter_start, Clock::now());
    rec.total_time_s = Seconds(start, Clock::now());
    summary.records.push_back(rec);
    summary.iterations = it;
    if (log_) PrintIterationRow(*log_, rec);
    lambda = lambda > 1e-6 ? lambda / 10.0 : 0.0;
    if (change <= options_.function_tolerance * std::abs(old_cost)) {
      summary.termination = TerminationType::kConverged;
      summary.message = "relative cost decrease below function_tolerance";
      break;
    }
    if (step_norm <= options_.parameter_tolerance * (x_norm + options_.parameter_tolerance)) {
      summary.termination = TerminationType::kConverged;
      summary.message = "step below parameter_tolerance";
      break;
    }
  }
  summary.final_cost = cost;
  summary.gradient_max_norm = g.lpNorm<Eigen::Infinity>();
  summary.evaluations = objective.counts();
  summary.wall_time_s = Seconds(start, Clock::now());
  return summary;
}

}  // namespace pemcal
