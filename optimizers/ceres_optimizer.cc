#include "optimizers/ceres_optimizer.h"

#include <ceres/first_order_function.h>
#include <ceres/gradient_problem.h>
#include <ceres/gradient_problem_solver.h>
#include <ceres/iteration_callback.h>
#include <ceres/types.h>
#include <glog/logging.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <ostream>

namespace pemcal {

namespace {

using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

const ceres::LineSearchDirectionType kDirections[] = {
    ceres::STEEPEST_DESCENT, ceres::NONLINEAR_CONJUGATE_GRADIENT, ceres::LBFGS, ceres::BFGS};
const ceres::LineSearchType kTypes[] = {ceres::ARMIJO, ceres::WOLFE};

std::string Join(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

// Ceres's parser accepts any letter case; YAML takes Ceres's spelling only.
bool ParseDirection(const std::string& name, ceres::LineSearchDirectionType* type) {
  return ceres::StringToLineSearchDirectionType(name, type) &&
         name == ceres::LineSearchDirectionTypeToString(*type);
}

bool ParseType(const std::string& name, ceres::LineSearchType* type) {
  return ceres::StringToLineSearchType(name, type) && name == ceres::LineSearchTypeToString(*type);
}

// Ceres 2.1 logs a few warnings whatever logging_type says (e.g. every
// restart of nonlinear conjugate gradients). glog's minimum level is raised to
// ERROR for the duration of a solve and restored afterwards; errors and
// fatal checks still reach stderr.
class QuietGlog {
 public:
  QuietGlog() : saved_(FLAGS_minloglevel) {
    FLAGS_minloglevel = std::max(saved_, static_cast<int>(google::GLOG_ERROR));
  }
  ~QuietGlog() { FLAGS_minloglevel = saved_; }
  QuietGlog(const QuietGlog&) = delete;
  QuietGlog& operator=(const QuietGlog&) = delete;

 private:
  int saved_;
};

// Shared between the function wrapper and the iteration callback.
struct RunState {
  std::exception_ptr error;
  std::string error_text;
};

class ObjectiveFunction : public ceres::FirstOrderFunction {
 public:
  ObjectiveFunction(const Objective* objective, RunState* state)
      : objective_(objective), state_(state), x_(objective->NumParameters()) {}

  bool Evaluate(const double* const parameters, double* cost, double* gradient) const override {
    if (state_->error) return false;  // stopping: evaluate nothing more
    try {
      x_ = Eigen::Map<const Eigen::VectorXd>(parameters, x_.size());
      if (!objective_->Evaluate(x_, cost, gradient ? &g_ : nullptr, nullptr)) return false;
      if (!std::isfinite(*cost)) return false;
      if (gradient) {
        if (!g_.allFinite()) return false;
        Eigen::Map<Eigen::VectorXd>(gradient, x_.size()) = g_;
      }
      return true;
    } catch (const std::exception& e) {
      state_->error = std::current_exception();
      state_->error_text = e.what();
    } catch (...) {
      state_->error = std::current_exception();
      state_->error_text = "an exception of unknown type";
    }
    return false;
  }
  int NumParameters() const override { return static_cast<int>(x_.size()); }

 private:
  const Objective* objective_;
  RunState* state_;
  mutable Eigen::VectorXd x_, g_;
};

class RecordingCallback : public ceres::IterationCallback {
 public:
  RecordingCallback(const RunState* state, std::vector<IterationRecord>* records, std::ostream* log)
      : state_(state), records_(records), log_(log) {}

  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    IterationRecord r;
    r.iteration = s.iteration;
    r.cost = s.cost;
    r.cost_change = s.cost_change;
    r.gradient_norm = s.gradient_max_norm;
    r.step_norm = s.step_norm;
    r.step_size = s.step_size;
    r.line_search_evaluations = s.line_search_function_evaluations;
    r.iteration_time_s = s.iteration_time_in_seconds;
    r.total_time_s = s.cumulative_time_in_seconds;
    last_ = r;
    if (s.iteration > 0) records_->push_back(r);
    if (log_) {
      if (s.iteration == 0) PrintIterationHeader(*log_);
      PrintIterationRow(*log_, r);
    }
    return state_->error ? ceres::SOLVER_ABORT : ceres::SOLVER_CONTINUE;
  }
  /// The latest iteration Ceres reported (the start if none followed).
  const IterationRecord& last() const { return last_; }
  bool called() const { return last_.iteration >= 0; }

 private:
  const RunState* state_;
  std::vector<IterationRecord>* records_;
  std::ostream* log_;
  IterationRecord last_ = [] {
    IterationRecord r;
    r.iteration = -1;
    return r;
  }();
};

// The Ceres options of ours; false (with *why) for unknown names.
bool ToCeres(const CeresOptions& o, ceres::GradientProblemSolver::Options* c, std::string* why) {
  if (!ParseDirection(o.line_search_direction, &c->line_search_direction_type)) {
    *why = "unknown line_search_direction '" + o.line_search_direction +
           "'; expected one of: " + Join(CeresLineSearchDirectionNames());
    return false;
  }
  if (!ParseType(o.line_search_type, &c->line_search_type)) {
    *why = "unknown line_search_type '" + o.line_search_type +
           "'; expected one of: " + Join(CeresLineSearchTypeNames());
    return false;
  }
  c->max_num_iterations = o.max_num_iterations;
  c->function_tolerance = o.function_tolerance;
  c->gradient_tolerance = o.gradient_tolerance;
  c->parameter_tolerance = o.parameter_tolerance;
  c->max_lbfgs_rank = o.max_lbfgs_rank;
  c->logging_type = ceres::SILENT;
  c->minimizer_progress_to_stdout = false;
  c->update_state_every_iteration = true;
  return true;
}

// Ceres's CONVERGENCE (its own tolerances) only ends the run: kStalled,
// which CertifyConvergence turns into kConverged when the scaled gradient is
// small enough.
TerminationType FromCeres(ceres::TerminationType t) {
  switch (t) {
    case ceres::CONVERGENCE:
    case ceres::USER_SUCCESS:
      return TerminationType::kStalled;
    case ceres::NO_CONVERGENCE:
      return TerminationType::kMaxIterations;
    case ceres::FAILURE:
    case ceres::USER_FAILURE:
      return TerminationType::kNumericalFailure;
  }
  return TerminationType::kNumericalFailure;
}

}  // namespace

std::vector<std::string> CeresLineSearchDirectionNames() {
  std::vector<std::string> out;
  for (const auto d : kDirections) out.emplace_back(ceres::LineSearchDirectionTypeToString(d));
  return out;
}

std::vector<std::string> CeresLineSearchTypeNames() {
  std::vector<std::string> out;
  for (const auto t : kTypes) out.emplace_back(ceres::LineSearchTypeToString(t));
  return out;
}

CeresOptions CeresOptions::FromConfig(const ConfigNode& s) {
  CeresOptions o;
  s.Accept("name");
  s.Accept("derivatives");  // read by the application (autodiff | numeric)
  o.line_search_direction = s.GetChoice(
      "line_search_direction", o.line_search_direction, CeresLineSearchDirectionNames());
  o.line_search_type =
      s.GetChoice("line_search_type", o.line_search_type, CeresLineSearchTypeNames());
  o.max_num_iterations = s.GetInt("max_num_iterations", o.max_num_iterations, 0, 1000000);
  o.function_tolerance = s.GetDouble("function_tolerance", o.function_tolerance, 0.0, 1.0);
  o.gradient_tolerance = s.GetDouble("gradient_tolerance", o.gradient_tolerance, 0.0, 1e300);
  o.parameter_tolerance = s.GetDouble("parameter_tolerance", o.parameter_tolerance, 0.0, 1.0);
  o.max_lbfgs_rank = s.GetInt("max_lbfgs_rank", o.max_lbfgs_rank, 1, 1000);
  o.scaled_gradient_tolerance = ParseScaledGradientTolerance(s);
  // Combinations Ceres rejects (e.g. BFGS with ARMIJO), in Ceres's words.
  ceres::GradientProblemSolver::Options c;
  std::string why;
  if (ToCeres(o, &c, &why) && !c.IsValid(&why)) s.AddError("", "Ceres rejects the options: " + why);
  return o;
}

std::string CeresOptions::Validate() const {
  ceres::GradientProblemSolver::Options c;
  std::string why;
  if (!ToCeres(*this, &c, &why)) return why;
  if (!c.IsValid(&why)) return "Ceres rejects the options: " + why;
  return "";
}

Summary CeresOptimizer::Minimize(const Objective& objective, Eigen::VectorXd* x) const {
  const auto start = Clock::now();
  Summary summary;
  summary.optimizer =
      name() + "(" + options_.line_search_direction + "/" + options_.line_search_type + ")";
  summary.scaled_gradient_tolerance = options_.scaled_gradient_tolerance;
  objective.ResetCounts();
  const auto finish = [&](TerminationType type, const std::string& message) {
    summary.termination = type;
    summary.message = message;
    summary.evaluations = objective.counts();
    summary.wall_time_s = Seconds(start, Clock::now());
    return summary;
  };
  ceres::GradientProblemSolver::Options copts;
  std::string why;
  if (!ToCeres(options_, &copts, &why) || !copts.IsValid(&why)) {
    return finish(TerminationType::kInvalidOptions, "Ceres rejects the options: " + why);
  }
  const int n = static_cast<int>(x->size());
  if (n == 0 || n != objective.NumParameters()) {
    return finish(TerminationType::kInvalidOptions,
                  "x has " + std::to_string(n) + " entries; the objective has " +
                      std::to_string(objective.NumParameters()) + " parameters");
  }

  RunState state;
  RecordingCallback callback(&state, &summary.records, log_);
  copts.callbacks.push_back(&callback);
  ceres::GradientProblem problem(new ObjectiveFunction(&objective, &state));  // takes ownership
  ceres::GradientProblemSolver::Summary cs;
  Eigen::VectorXd xs = *x;
  {
    const QuietGlog quiet;
    ceres::Solve(copts, problem, xs.data(), &cs);
  }

  summary.iterations = static_cast<int>(summary.records.size());
  if (!callback.called()) {  // Ceres stopped before iteration 0: the start failed
    if (state.error) {
      return finish(TerminationType::kNumericalFailure,
                    "the objective threw an exception at the start: " + state.error_text);
    }
    return finish(
        TerminationType::kNumericalFailure,
        "the cost cannot be evaluated at the initial parameters (Ceres: " + cs.message + ")");
  }
  // With update_state_every_iteration, xs holds the last accepted iterate
  // even when Ceres reports FAILURE.
  *x = xs;
  const IterationRecord& last = callback.last();
  summary.initial_cost = cs.initial_cost;
  summary.final_cost = last.cost;
  summary.gradient_max_norm = last.gradient_norm;
  TerminationType type = FromCeres(cs.termination_type);
  std::string message = "Ceres " +
                        std::string(ceres::TerminationTypeToString(cs.termination_type)) + ": " +
                        cs.message;
  if (state.error) {
    type = TerminationType::kNumericalFailure;
    message = "the objective threw an exception during the Ceres solve: " + state.error_text;
  }
  summary.termination = type;
  summary.message = message;
  if (!state.error) CertifyConvergence(objective, *x, &summary);
  return finish(summary.termination, summary.message);
}

}  // namespace pemcal
