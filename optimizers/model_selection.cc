#include "optimizers/model_selection.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <ostream>
#include <sstream>

#include "framework/identifiability.h"
#include "framework/statistics.h"
#include "optimizers/frozen_weights.h"

namespace pemcal {

namespace {

struct Fit {
  std::unique_ptr<CalibrationProblem> problem;
  Eigen::VectorXd theta;  ///< full, at the estimate
  Eigen::VectorXd x;      ///< free entries, at the estimate
  double cost = std::numeric_limits<double>::quiet_NaN();
  int free = 0;
  int iterations = 0;
  std::vector<double> costs;  ///< Summary::CostHistory
  bool converged = false;
  bool identifiable = false;
};

// A problem with its objective and start, before any minimisation.
struct Prepared {
  std::unique_ptr<CalibrationProblem> problem;
  std::unique_ptr<Objective> objective;
  Eigen::VectorXd x;
};

Prepared Prepare(const SelectionProblemFactory& factory,
                 const std::vector<std::string>& free,
                 const Eigen::VectorXd* from,
                 const Eigen::VectorXd* start_free,
                 DerivativeMethod derivatives,
                 int threads) {
  Prepared p;
  Eigen::VectorXd start;
  p.problem = factory(free, from, &start);
  const ParameterLayout& layout = p.problem->layout();
  p.x = start_free && start_free->size() == layout.num_free() ? *start_free
        : start.size() == layout.size()                       ? layout.FreeValues(start)
                                                              : layout.FreeValues();
  p.objective = p.problem->MakeObjective(derivatives);
  p.objective->SetThreads(threads);
  return p;
}

// The exact gradient and Fisher information at x (the autodiff objective
// remembers them, so the fit that may follow starts without a new pass).
bool ExactAt(const Prepared& p,
             DerivativeMethod derivatives,
             int threads,
             double* cost,
             Eigen::VectorXd* g,
             Eigen::MatrixXd* fisher) {
  if (derivatives == DerivativeMethod::kAutoDiff) {
    return p.objective->Evaluate(p.x, cost, g, fisher);
  }
  std::unique_ptr<Objective> exact = p.problem->MakeObjective(DerivativeMethod::kAutoDiff);
  exact->SetThreads(threads);
  return exact->Evaluate(p.x, cost, g, fisher);
}

Fit Minimize(Prepared p, Optimizer& optimizer, DerivativeMethod derivatives, int threads) {
  Fit fit;
  fit.free = p.problem->layout().num_free();
  optimizer.set_log(nullptr);
  const FrozenWeightsSummary s =
      MinimizeWithFrozenWeights(*p.problem, optimizer, *p.objective, &p.x, nullptr);
  fit.iterations = s.summary.iterations;
  fit.costs = s.summary.CostHistory();
  if (!s.summary.IsUsable()) return fit;
  fit.theta = p.problem->layout().Expand(p.x);
  fit.cost = s.summary.final_cost;
  fit.converged = s.summary.IsConverged();
  if (fit.converged) {
    double v;
    Eigen::VectorXd g;
    Eigen::MatrixXd fisher;
    if (ExactAt(p, derivatives, threads, &v, &g, &fisher)) {
      fit.identifiable =
          AnalyzeIdentifiability(fisher, p.problem->layout().FreeEntryNames()).identifiable;
    }
  }
  fit.x = p.x;
  fit.problem = std::move(p.problem);
  return fit;
}

std::string Format(double v, int precision) {
  std::ostringstream ss;
  ss.setf(std::ios::fixed);
  ss.precision(precision);
  ss << v;
  return ss.str();
}

}  // namespace

SelectionResult SelectModel(const SelectionPlan& plan,
                            const SelectionProblemFactory& factory,
                            Optimizer& optimizer,
                            DerivativeMethod derivatives,
                            int threads,
                            const Eigen::VectorXd* base_start,
                            std::ostream* log) {
  const auto t0 = std::chrono::steady_clock::now();
  SelectionResult result;
  result.free = plan.base;
  Fit kept = Minimize(Prepare(factory, plan.base, nullptr, base_start, derivatives, threads),
                      optimizer,
                      derivatives,
                      threads);
  result.base_cost = kept.cost;
  result.base_costs = kept.costs;
  result.base_converged = kept.converged;
  if (!kept.converged) {
    if (log) *log << "model selection: the base model did not converge; no candidate tried\n";
    result.theta = kept.theta;
    return result;
  }
  // n of the BIC penalty: the measurement samples of the base model's filter
  // (one value-only pass).
  if (plan.bic) result.samples = kept.problem->Diagnose(kept.theta).samples;
  const double log_n = result.samples > 1 ? std::log(static_cast<double>(result.samples)) : 0.0;
  result.problem = std::move(kept.problem);
  result.x = kept.x;
  for (const SelectionCandidate& c : plan.candidates) {
    SelectionStep step;
    step.candidate = c.name;
    step.blocks = c.blocks;
    std::vector<std::string> free = result.free;
    for (const std::string& b : c.blocks) {
      if (std::find(free.begin(), free.end(), b) == free.end()) free.push_back(b);
    }
    Prepared prepared = Prepare(factory, free, &kept.theta, nullptr, derivatives, threads);
    step.dof = prepared.problem->layout().num_free() - kept.free;
    step.chi2_quantile = step.dof > 0 ? ChiSquareQuantile(plan.level, step.dof) : 0.0;
    step.bic_penalty = step.dof > 0 ? step.dof * log_n : 0.0;
    step.threshold = std::max(step.chi2_quantile, step.bic_penalty);
    // Screening at the start, which is the kept estimate with the new block
    // at its null value: a candidate the data cannot determine there, or
    // whose Gauss-Newton prediction of the optimum, V - g' I^-1 g / 2, is
    // far from the test's quantile (below a quarter of it), is not fitted.
    // The prediction is the score statistic where the start is the kept
    // model itself; a quarter leaves room for the quadratic model's error.
    double v0;
    Eigen::VectorXd g0;
    Eigen::MatrixXd f0;
    if (step.dof > 0 && ExactAt(prepared, derivatives, threads, &v0, &g0, &f0)) {
      const IdentifiabilityReport id =
          AnalyzeIdentifiability(f0, prepared.problem->layout().FreeEntryNames());
      const double predicted = id.identifiable
                                   ? 2.0 * (kept.cost - v0) + g0.dot(f0.ldlt().solve(g0))
                                   : std::numeric_limits<double>::quiet_NaN();
      if (!id.identifiable || predicted < 0.25 * step.threshold) {
        step.screened = true;
        step.statistic = predicted;
        step.reason = id.identifiable ? "the likelihood does not support it (predicted)"
                                      : "not identifiable from this recording";
        result.steps.push_back(step);
        continue;
      }
    }
    Fit fit = Minimize(std::move(prepared), optimizer, derivatives, threads);
    step.cost = fit.cost;
    step.converged = fit.converged;
    step.identifiable = fit.identifiable;
    step.iterations = fit.iterations;
    step.costs = fit.costs;
    step.statistic =
        fit.converged ? 2.0 * (kept.cost - fit.cost) : std::numeric_limits<double>::quiet_NaN();
    if (step.dof <= 0) {
      step.reason = "adds no free entry";
    } else if (!fit.converged) {
      step.reason = "its fit did not converge";
    } else if (!fit.identifiable) {
      step.reason = "not identifiable from this recording";
    } else if (!(step.statistic > step.threshold)) {
      step.reason = "the likelihood does not support it";
    } else {
      step.kept = true;
      step.reason = "kept";
    }
    if (step.kept) {
      result.free = free;
      result.problem = std::move(fit.problem);
      result.x = fit.x;
      kept.theta = fit.theta;
      kept.cost = fit.cost;
      kept.free = fit.free;
    }
    result.steps.push_back(step);
  }
  result.theta = kept.theta;
  result.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (log) *log << SelectionTable(result, plan.level);
  return result;
}

std::string SelectionTable(const SelectionResult& result, double level) {
  std::ostringstream ss;
  ss << "model selection (likelihood-ratio tests at " << level;
  if (result.samples > 1) ss << " and BIC's penalty dof ln " << result.samples;
  ss << ", " << Format(result.wall_time_s, 2) << " s): base cost " << Format(result.base_cost, 3)
     << "\n";
  std::size_t width = 9;
  for (const SelectionStep& s : result.steps) width = std::max(width, s.candidate.size());
  ss << "  candidate" << std::string(width - 9, ' ')
     << "  dof      2 dV      threshold  decision\n";
  for (const SelectionStep& s : result.steps) {
    std::string name = s.candidate;
    name.resize(width, ' ');
    std::string stat = std::isfinite(s.statistic) ? Format(s.statistic, 1) : "-";
    stat.insert(0, std::max<int>(0, 9 - static_cast<int>(stat.size())), ' ');
    std::string thr = Format(s.threshold, 2);
    thr.insert(0, std::max<int>(0, 15 - static_cast<int>(thr.size())), ' ');
    ss << "  " << name << " " << (s.dof < 10 ? "  " : " ") << s.dof << " " << stat << thr << "  "
       << (s.kept ? "kept" : "left fixed: " + s.reason)
       << (s.screened ? "" : " (" + std::to_string(s.iterations) + " iterations)") << "\n";
  }
  ss << "  selected:";
  for (const std::string& b : result.free) ss << " " << b;
  ss << "\n";
  return ss.str();
}

}  // namespace pemcal
