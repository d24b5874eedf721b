#include "optimizers/nlopt_optimizer.h"

#include <nlopt.h>

#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <memory>
#include <ostream>
#include <sstream>
#include <type_traits>

namespace pemcal {

namespace {

using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

// Algorithms that NLopt refuses to run without a subsidiary optimizer.
bool NeedsLocalOptimizer(const std::string& name) {
  return name == "AUGLAG" || name == "AUGLAG_EQ" || name == "G_MLSL" || name == "G_MLSL_LDS";
}

bool AcceptsLocalOptimizer(const std::string& name) {
  return name.find("AUGLAG") != std::string::npos || name.find("MLSL") != std::string::npos;
}

bool IsGlobal(const std::string& name) { return !name.empty() && name[0] == 'G'; }

std::string Join(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

// Everything the C callback needs; it lives on Minimize's stack.
struct CallbackState {
  const Objective* objective = nullptr;
  nlopt_opt opt = nullptr;
  double fail_value = 0.0;
  int evaluations = 0;
  int failed = 0;
  std::exception_ptr error;
  std::string error_text;
  // The best point so far and, if the evaluation there had one, its gradient.
  double best_cost = std::numeric_limits<double>::infinity();
  Eigen::VectorXd best_x, best_gradient;
  bool best_has_gradient = false;
  int evaluations_at_best = 0;
  Clock::time_point start, time_at_best;
  std::vector<IterationRecord>* records = nullptr;
  std::ostream* log = nullptr;
};

// The body of the callback; may throw (caught by the C entry point below).
double EvaluateForNlopt(CallbackState* s, unsigned n, const double* x, double* grad) {
  ++s->evaluations;
  const Eigen::VectorXd xv = Eigen::Map<const Eigen::VectorXd>(x, n);
  double cost = 0.0;
  Eigen::VectorXd g;
  const bool ok = s->objective->Evaluate(xv, &cost, grad ? &g : nullptr, nullptr) &&
                  std::isfinite(cost) && (!grad || g.allFinite());
  if (!ok) {
    ++s->failed;
    if (grad) Eigen::Map<Eigen::VectorXd>(grad, n).setZero();
    return s->fail_value;
  }
  if (grad) Eigen::Map<Eigen::VectorXd>(grad, n) = g;
  if (cost < s->best_cost) {
    const auto now = Clock::now();
    IterationRecord r;
    r.iteration = s->evaluations;
    r.cost = cost;
    r.cost_change = s->best_cost - cost;
    r.gradient_norm = grad ? g.lpNorm<Eigen::Infinity>() : std::numeric_limits<double>::quiet_NaN();
    r.step_norm = (xv - s->best_x).norm();
    r.step_size = 1.0;
    r.line_search_evaluations = s->evaluations - s->evaluations_at_best;
    r.iteration_time_s = Seconds(s->time_at_best, now);
    r.total_time_s = Seconds(s->start, now);
    s->records->push_back(r);
    if (s->log) PrintIterationRow(*s->log, r);
    s->best_cost = cost;
    s->best_x = xv;
    s->best_has_gradient = grad != nullptr;
    if (grad) s->best_gradient = g;
    s->evaluations_at_best = s->evaluations;
    s->time_at_best = now;
  }
  return cost;
}

extern "C" {
// The objective NLopt calls. Nothing may unwind through NLopt's C frames:
// an exception is stored, NLopt is told to stop, and the caller reports it.
static double PemcalNloptObjective(unsigned n, const double* x, double* grad, void* data) {
  auto* s = static_cast<CallbackState*>(data);
  if (s->error) {  // NLopt may call once more before it sees the stop request
    if (grad) {
      for (unsigned i = 0; i < n; ++i) grad[i] = 0.0;
    }
    return s->fail_value;
  }
  try {
    return EvaluateForNlopt(s, n, x, grad);
  } catch (const std::exception& e) {
    s->error = std::current_exception();
    s->error_text = e.what();
  } catch (...) {
    s->error = std::current_exception();
    s->error_text = "an exception of unknown type";
  }
  nlopt_force_stop(s->opt);
  if (grad) {
    for (unsigned i = 0; i < n; ++i) grad[i] = 0.0;
  }
  return s->fail_value;
}
}  // extern "C"

struct NloptDeleter {
  void operator()(nlopt_opt opt) const { nlopt_destroy(opt); }
};
using NloptHandle = std::unique_ptr<std::remove_pointer_t<nlopt_opt>, NloptDeleter>;

nlopt_algorithm AlgorithmFromName(const std::string& name) {
  return nlopt_algorithm_from_string(name.c_str());
}

// Applies the stopping rules shared by the main and the subsidiary optimizer.
void SetStoppingRules(const NloptOptions& o, nlopt_opt opt) {
  nlopt_set_ftol_rel(opt, o.ftol_rel);
  nlopt_set_ftol_abs(opt, o.ftol_abs);
  nlopt_set_xtol_rel(opt, o.xtol_rel);
}

// NLopt's own stopping tests (cost or step change, roundoff) only end the
// run: they map to kStalled, which CertifyConvergence turns into kConverged
// when the scaled gradient at the returned point is small enough.
TerminationType FromNlopt(nlopt_result r) {
  switch (r) {
    case NLOPT_SUCCESS:
    case NLOPT_STOPVAL_REACHED:
    case NLOPT_FTOL_REACHED:
    case NLOPT_XTOL_REACHED:
    case NLOPT_ROUNDOFF_LIMITED:
      return TerminationType::kStalled;
    case NLOPT_MAXEVAL_REACHED:
    case NLOPT_MAXTIME_REACHED:
      return TerminationType::kMaxIterations;
    case NLOPT_INVALID_ARGS:
      return TerminationType::kInvalidOptions;
    case NLOPT_FAILURE:
    case NLOPT_OUT_OF_MEMORY:
    case NLOPT_FORCED_STOP:
    default:
      return TerminationType::kNumericalFailure;
  }
}

}  // namespace

std::vector<std::string> NloptAlgorithmNames() {
  std::vector<std::string> names;
  for (int i = 0; i < NLOPT_NUM_ALGORITHMS; ++i) {
    const char* s = nlopt_algorithm_to_string(static_cast<nlopt_algorithm>(i));
    if (s) names.emplace_back(s);
  }
  return names;
}

bool IsNloptAlgorithm(const std::string& name) {
  return !name.empty() && static_cast<int>(AlgorithmFromName(name)) >= 0;
}

NloptOptions NloptOptions::FromConfig(const ConfigNode& s) {
  NloptOptions o;
  s.Accept("name");
  s.Accept("derivatives");  // read by the application (autodiff | numeric)
  const std::vector<std::string> names = NloptAlgorithmNames();
  o.algorithm = s.GetChoice("algorithm", o.algorithm, names);
  if (s.Has("local_algorithm")) {
    o.local_algorithm = s.GetChoice("local_algorithm", "LD_LBFGS", names);
    if (!AcceptsLocalOptimizer(o.algorithm)) {
      s.AddError("local_algorithm",
                 "is used only by the AUGLAG and MLSL algorithms, not by " + o.algorithm);
    }
  }
  o.max_evaluations = s.GetInt("max_evaluations", o.max_evaluations, 1, 1000000000);
  o.max_time_s = s.GetDouble("max_time_s", o.max_time_s, 0.0, 1e9);
  o.ftol_rel = s.GetDouble("ftol_rel", o.ftol_rel, 0.0, 1.0);
  o.ftol_abs = s.GetDouble("ftol_abs", o.ftol_abs, 0.0, 1e300);
  o.xtol_rel = s.GetDouble("xtol_rel", o.xtol_rel, 0.0, 1.0);
  o.initial_step = s.GetDouble("initial_step", o.initial_step, 0.0, 1e9);
  o.scaled_gradient_tolerance = ParseScaledGradientTolerance(s);
  if (s.Has("bounds")) {
    const ConfigNode b = s.Section("bounds");
    const bool rel = b.Has("relative_box"), abs = b.Has("absolute_box");
    if (rel && abs) {
      b.AddError("absolute_box", "give either relative_box or absolute_box, not both");
    } else if (!rel && !abs) {
      s.AddError("bounds", "expected {relative_box: r} or {absolute_box: a}");
    }
    if (rel) {
      o.box = Box::kRelative;
      o.box_size = b.GetDouble("relative_box", 0.5, 1e-12, 1e6);
    } else if (abs) {
      o.box = Box::kAbsolute;
      o.box_size = b.GetDouble("absolute_box", 0.1, 1e-300, 1e300);
    }
  } else if (IsGlobal(o.algorithm)) {
    s.AddError("bounds",
               "missing; the global algorithm " + o.algorithm +
                   " needs a finite box, e.g. bounds: {relative_box: 0.5}");
  }
  return o;
}

std::string NloptOptions::Validate() const {
  if (!IsNloptAlgorithm(algorithm)) {
    return "algorithm '" + algorithm +
           "' is not an NLopt algorithm; expected one of: " + Join(NloptAlgorithmNames());
  }
  if (!local_algorithm.empty() && !IsNloptAlgorithm(local_algorithm)) {
    return "local_algorithm '" + local_algorithm + "' is not an NLopt algorithm";
  }
  if (max_evaluations < 1) return "max_evaluations must be >= 1";
  if (!(max_time_s >= 0.0)) return "max_time_s must be >= 0";
  if (!(ftol_rel >= 0.0 && ftol_abs >= 0.0 && xtol_rel >= 0.0)) {
    return "ftol_rel, ftol_abs and xtol_rel must be >= 0";
  }
  if (!(initial_step >= 0.0)) return "initial_step must be >= 0";
  if (box != Box::kNone && !(box_size > 0.0)) return "the bounds' box size must be > 0";
  if (box == Box::kNone && IsGlobal(algorithm)) {
    return "the global algorithm " + algorithm + " needs bounds";
  }
  return "";
}

Summary NloptOptimizer::Minimize(const Objective& objective, Eigen::VectorXd* x) const {
  const auto start = Clock::now();
  Summary summary;
  summary.optimizer = name() + "(" + options_.algorithm + ")";
  summary.scaled_gradient_tolerance = options_.scaled_gradient_tolerance;
  objective.ResetCounts();
  const auto finish = [&](TerminationType type, const std::string& message) {
    summary.termination = type;
    summary.message = message;
    summary.evaluations = objective.counts();
    summary.wall_time_s = Seconds(start, Clock::now());
    return summary;
  };
  const std::string invalid = options_.Validate();
  if (!invalid.empty()) return finish(TerminationType::kInvalidOptions, invalid);
  const int n = static_cast<int>(x->size());
  if (n == 0 || n != objective.NumParameters()) {
    return finish(TerminationType::kInvalidOptions,
                  "x has " + std::to_string(n) + " entries; the objective has " +
                      std::to_string(objective.NumParameters()) + " parameters");
  }

  // The start: its cost (for f_fail), gradient, and a check that it is usable.
  double cost0 = 0.0;
  Eigen::VectorXd g0;
  if (!objective.Evaluate(*x, &cost0, &g0, nullptr) || !std::isfinite(cost0)) {
    return finish(TerminationType::kNumericalFailure,
                  "the cost cannot be evaluated at the initial parameters");
  }
  summary.initial_cost = summary.final_cost = cost0;
  summary.gradient_max_norm = g0.lpNorm<Eigen::Infinity>();
  if (log_) {
    PrintIterationHeader(*log_);
    IterationRecord r0;
    r0.cost = cost0;
    r0.gradient_norm = summary.gradient_max_norm;
    r0.total_time_s = Seconds(start, Clock::now());
    PrintIterationRow(*log_, r0);
  }

  NloptHandle opt(nlopt_create(AlgorithmFromName(options_.algorithm), n));
  if (!opt) {
    return finish(
        TerminationType::kInvalidOptions,
        "NLopt cannot create " + options_.algorithm + " for " + std::to_string(n) + " parameters");
  }
  CallbackState state;
  state.objective = &objective;
  state.opt = opt.get();
  state.fail_value = std::abs(cost0) + 1e10 * (1.0 + std::abs(cost0));
  state.best_cost = cost0;
  state.best_x = *x;
  state.best_gradient = g0;
  state.best_has_gradient = true;
  state.start = state.time_at_best = Clock::now();
  state.records = &summary.records;
  state.log = log_;

  nlopt_set_min_objective(opt.get(), PemcalNloptObjective, &state);
  SetStoppingRules(options_, opt.get());
  nlopt_set_maxeval(opt.get(), options_.max_evaluations);
  nlopt_set_maxtime(opt.get(), options_.max_time_s);
  if (options_.initial_step > 0.0) nlopt_set_initial_step1(opt.get(), options_.initial_step);
  if (options_.box != NloptOptions::Box::kNone) {
    Eigen::VectorXd half(n);
    for (int i = 0; i < n; ++i) {
      half[i] = options_.box == NloptOptions::Box::kRelative
                    ? options_.box_size * std::max(std::abs((*x)[i]), 1.0)
                    : options_.box_size;
    }
    const Eigen::VectorXd lower = *x - half, upper = *x + half;
    nlopt_set_lower_bounds(opt.get(), lower.data());
    nlopt_set_upper_bounds(opt.get(), upper.data());
  }
  NloptHandle local;
  const std::string local_name =
      options_.local_algorithm.empty() && NeedsLocalOptimizer(options_.algorithm)
          ? std::string("LD_LBFGS")
          : options_.local_algorithm;
  if (!local_name.empty()) {
    local.reset(nlopt_create(AlgorithmFromName(local_name), n));
    if (!local) {
      return finish(TerminationType::kInvalidOptions,
                    "NLopt cannot create the local algorithm " + local_name);
    }
    SetStoppingRules(options_, local.get());
    nlopt_set_local_optimizer(opt.get(), local.get());  // NLopt copies it
  }

  Eigen::VectorXd xn = *x;
  double f_opt = cost0;
  const nlopt_result result = nlopt_optimize(opt.get(), xn.data(), &f_opt);

  // The best point of our own bookkeeping: NLopt's x on failure is unspecified.
  *x = state.best_x;
  summary.final_cost = state.best_cost;
  summary.iterations = state.evaluations;
  std::ostringstream message;
  message << "NLopt " << options_.algorithm << ": " << nlopt_result_to_string(result);
  if (result == NLOPT_INVALID_ARGS || result == NLOPT_FAILURE) {
    const char* why = nlopt_get_errmsg(opt.get());
    if (why) message << " (" << why << ")";
  }
  if (state.failed > 0) {
    message << "; " << state.failed << " evaluation(s) failed (outside the objective's domain)";
  }
  TerminationType type = FromNlopt(result);
  if (state.error) {
    type = TerminationType::kNumericalFailure;
    message.str("");
    message << "the objective threw an exception during NLopt " << options_.algorithm << ": "
            << state.error_text;
  }
  summary.gradient_max_norm = state.best_has_gradient
                                  ? state.best_gradient.lpNorm<Eigen::Infinity>()
                                  : std::numeric_limits<double>::quiet_NaN();
  summary.termination = type;
  summary.message = message.str();
  if (!state.error) CertifyConvergence(objective, *x, &summary);
  return finish(summary.termination, summary.message);
  return finish(type, message.str());
}

}  // namespace pemcal
