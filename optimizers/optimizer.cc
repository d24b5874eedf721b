#include "optimizers/optimizer.h"

#include <cstdio>
#include <ostream>
#include <sstream>

namespace pemcal {

std::string ToString(TerminationType type) {
  switch (type) {
    case TerminationType::kConverged:
      return "converged";
    case TerminationType::kRoundoffLimited:
      return "roundoff_limited";
    case TerminationType::kMaxIterations:
      return "max_iterations";
    case TerminationType::kNumericalFailure:
      return "numerical_failure";
    case TerminationType::kInvalidOptions:
      return "invalid_options";
  }
  return "unknown";
}

std::string Summary::BriefReport() const {
  std::ostringstream ss;
  ss << optimizer << ": " << ToString(termination) << " after " << iterations
     << " iterations, cost " << initial_cost << " -> " << final_cost << ", |gradient|_max "
     << gradient_max_norm << ", " << evaluations.cost + evaluations.gradient +
                                          evaluations.curvature
     << " evaluations, " << wall_time_s << " s";
  if (!message.empty()) ss << " (" << message << ")";
  return ss.str();
}

void PrintIterationHeader(std::ostream& out) {
  out << "iter      cost            cost_change  |gradient|   |step|       alpha     lambda    "
         "ls_evals  iter_time  total_time\n";
}

void PrintIterationRow(std::ostream& out, const IterationRecord& r) {
  char line[256];
  std::snprintf(line, sizeof(line),
                "%4d  %16.9e  %11.4e  %11.4e  %11.4e  %8.2e  %8.2e  %8d  %9.4f  %10.4f\n",
                r.iteration, r.cost, r.cost_change, r.gradient_norm, r.step_norm, r.step_size,
                r.damping, r.line_search_evaluations, r.iteration_time_s, r.total_time_s);
  out << line << std::flush;
}

}  // namespace pemcal
