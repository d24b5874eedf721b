#include "optimizers/optimizer.h"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdio>
#include <ostream>
#include <sstream>

namespace pemcal {

std::string ToString(TerminationType type) {
  switch (type) {
    case TerminationType::kConverged:
      return "converged";
    case TerminationType::kMaxIterations:
      return "max_iterations";
    case TerminationType::kStalled:
      return "stalled";
    case TerminationType::kNumericalFailure:
      return "numerical_failure";
    case TerminationType::kInvalidOptions:
      return "invalid_options";
  }
  return "unknown";
}

double ScaledGradient(const Eigen::VectorXd& g, const Eigen::MatrixXd& fisher) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const int n = static_cast<int>(g.size());
  if (fisher.rows() != n || fisher.cols() != n || !g.allFinite() || !fisher.allFinite()) {
    return nan;
  }
  if (n == 0) return 0.0;
  // Unit-diagonal scaling first, so that the eigenvalue floor is relative
  // to each parameter's own information (units do not matter).
  Eigen::VectorXd scale(n);
  for (int i = 0; i < n; ++i) scale[i] = fisher(i, i) > 0.0 ? 1.0 / std::sqrt(fisher(i, i)) : 1.0;
  const Eigen::MatrixXd scaled = scale.asDiagonal() * fisher * scale.asDiagonal();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(scaled);
  if (eig.info() != Eigen::Success) return nan;
  const Eigen::VectorXd along = eig.eigenvectors().transpose() * scale.cwiseProduct(g);
  double nu2 = 0.0;
  for (int i = 0; i < n; ++i) {
    const double lambda = eig.eigenvalues()[i];
    if (lambda >= kIdentifiabilityThreshold) nu2 += along[i] * along[i] / lambda;
  }
  return std::sqrt(nu2);
}

double ParseScaledGradientTolerance(const ConfigNode& section) {
  return section.GetDouble(
      "scaled_gradient_tolerance", kDefaultScaledGradientTolerance, 1e-12, 1e3);
}

bool CertifyConvergence(const Objective& objective, const Eigen::VectorXd& x, Summary* s) {
  double cost;
  Eigen::VectorXd g;
  Eigen::MatrixXd fisher;
  const bool ok = objective.HasCurvature() ? objective.Evaluate(x, &cost, &g, &fisher)
                                           : objective.Evaluate(x, &cost, &g, nullptr);
  if (!ok || !std::isfinite(cost)) {
    s->termination = TerminationType::kNumericalFailure;
    s->message += (s->message.empty() ? "" : "; ") +
                  std::string(
                      "the gradient and Fisher information cannot be evaluated at the "
                      "returned point");
    s->scaled_gradient = std::numeric_limits<double>::quiet_NaN();
    return false;
  }
  s->final_cost = cost;
  s->gradient_max_norm = g.lpNorm<Eigen::Infinity>();
  s->scaled_gradient = objective.HasCurvature() ? ScaledGradient(g, fisher)
                                                : std::numeric_limits<double>::quiet_NaN();
  const bool small = s->scaled_gradient <= s->scaled_gradient_tolerance;  // false for NaN
  std::ostringstream why;
  why << "scaled gradient " << s->scaled_gradient << " above scaled_gradient_tolerance "
      << s->scaled_gradient_tolerance;
  switch (s->termination) {
    case TerminationType::kConverged:
    case TerminationType::kStalled:
      if (small) {
        s->termination = TerminationType::kConverged;
      } else {
        s->termination = TerminationType::kStalled;
        s->message += (s->message.empty() ? "" : "; ") + why.str();
      }
      break;
    case TerminationType::kMaxIterations:
      if (small) {
        s->termination = TerminationType::kConverged;
      } else {
        s->message += (s->message.empty() ? "" : "; ") + why.str();
      }
      break;
    case TerminationType::kNumericalFailure:
    case TerminationType::kInvalidOptions:
      break;
  }
  return true;
}

std::string Summary::BriefReport() const {
  std::ostringstream ss;
  ss << optimizer << ": " << ToString(termination) << " after " << iterations
     << " iterations, cost " << initial_cost << " -> " << final_cost << ", scaled gradient "
     << scaled_gradient << " (tolerance " << scaled_gradient_tolerance << "), |gradient|_max "
     << gradient_max_norm << ", " << evaluations.cost + evaluations.gradient + evaluations.curvature
     << " evaluations, " << wall_time_s << " s";
  if (!message.empty()) ss << " (" << message << ")";
  return ss.str();
}

void PrintIterationHeader(std::ostream& out) {
  out << "iter      cost            cost_change  |gradient|   scaled_grad  |step|       "
         "step_size  ratio     tr_radius  evals  iter_time  total_time\n";
}

namespace {
// "%8.2e" or a dash where the backend has no such number.
std::string Cell(double v, const char* format, int width) {
  char cell[32];
  if (std::isnan(v)) {
    std::snprintf(cell, sizeof(cell), "%*s", width, "-");
  } else {
    std::snprintf(cell, sizeof(cell), format, v);
  }
  return cell;
}
}  // namespace

void PrintIterationRow(std::ostream& out, const IterationRecord& r) {
  char head[96];
  std::snprintf(head,
                sizeof(head),
                "%4d  %16.9e  %11.4e  %11.4e  ",
                r.iteration,
                r.cost,
                r.cost_change,
                r.gradient_norm);
  char tail[64];
  std::snprintf(tail,
                sizeof(tail),
                "  %5d  %9.4f  %10.4f\n",
                r.line_search_evaluations,
                r.iteration_time_s,
                r.total_time_s);
  out << head << Cell(r.scaled_gradient, "%11.4e", 11) << "  " << Cell(r.step_norm, "%11.4e", 11)
      << "  " << Cell(r.step_size, "%9.2e", 9) << "  " << Cell(r.ratio, "%8.2e", 8) << "  "
      << Cell(r.trust_radius, "%9.2e", 9) << tail << std::flush;
}

}  // namespace pemcal
