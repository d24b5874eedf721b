#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <ostream>
#include <sstream>
#include <thread>

#ifdef __linux__
#include <sched.h>
#endif

#include <yaml-cpp/yaml.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include "apps/pemcal/commands.h"
#include "apps/pemcal/exit_status.h"
#include "apps/pemcal/result_summary.h"
#include "apps/pemcal/result_yaml.h"
#include "framework/atomic_file.h"
#include "framework/autodiff_objective.h"
#include "framework/error.h"
#include "framework/identifiability.h"
#include "framework/model_fit.h"
#include "framework/sandwich.h"
#include "optimizers/frozen_weights.h"
#include "optimizers/model_selection.h"

namespace pemcal {

namespace {

// Standard errors of the free entries, grouped back into their blocks; an
// entry held fixed inside a free block (a gauge) has standard error 0.
std::vector<NamedValue> StandardErrors(const ParameterLayout& layout,
                                       const Eigen::MatrixXd& covariance) {
  std::vector<NamedValue> out;
  int i = 0;
  for (const auto& b : layout.blocks()) {
    if (!b.free) continue;
    NamedValue v{b.name, b.rows, b.cols, Eigen::VectorXd::Zero(b.size())};
    for (int j = 0; j < b.size(); ++j) {
      if (!b.IsEntryFree(j)) continue;
      v.values[j] = std::sqrt(std::max(0.0, covariance(i, i)));
      ++i;
    }
    out.push_back(v);
  }
  return out;
}

}  // namespace

ModelChoice ParseModelSection(const ConfigNode& model) {
  ModelChoice choice;
  choice.name = model.GetString("name", "");
  if (choice.name.empty()) {
    model.AddError("name", "missing; expected one of the models of `pemcal list`");
  } else if (!Models().Has(choice.name)) {
    model.AddError("name", Models().UnknownMessage(choice.name));
  } else {
    choice.plugin = Models().Create(choice.name);
    choice.config = choice.plugin->ParseCalibration(model);
  }
  return choice;
}

OptimizerChoice ParseOptimizerSection(const ConfigNode& section) {
  OptimizerChoice choice;
  choice.name = section.GetString("name", "gauss_newton");
  choice.derivatives =
      section.GetChoice("derivatives", "autodiff", {"autodiff", "numeric"}) == "numeric"
          ? DerivativeMethod::kNumeric
          : DerivativeMethod::kAutoDiff;
  choice.warm_start_samples =
      section.GetInt("warm_start_samples", choice.warm_start_samples, 0, 1 << 30);
  choice.threads = section.GetInt("threads", choice.threads, 0, 1024);
  if (!Optimizers().Has(choice.name)) {
    section.AddError("name", Optimizers().UnknownMessage(choice.name));
  } else {
    choice.optimizer = Optimizers().Create(choice.name, section);
  }
  return choice;
}

int EffectiveThreads(std::optional<int> requested, int configured) {
  const int n = requested.value_or(configured);
  if (n > 0) return n;
#ifdef __linux__
  // The cores this process may run on (a container's or taskset's share),
  // not every core of the machine.
  cpu_set_t allowed;
  if (sched_getaffinity(0, sizeof(allowed), &allowed) == 0) return std::max(1, CPU_COUNT(&allowed));
#endif
  return std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
}

std::string ParseDataPath(const ConfigNode& data,
                          const std::string& config_path,
                          const std::optional<std::string>& override_path) {
  if (override_path) return *override_path;
  if (!data.Has("path")) {
    data.AddError("path", "missing; give the log file here or with --data FILE");
  }
  return ResolveConfigPath(config_path, data.GetString("path", ""));
}

std::unique_ptr<CalibrationProblem> CreateCalibrationProblem(const ModelChoice& model,
                                                             std::shared_ptr<const Sequence> log,
                                                             const ConfigNode& cfg) {
  return CreateCalibrationProblem(*model.plugin, *model.config, std::move(log), cfg);
}

std::unique_ptr<CalibrationProblem> CreateCalibrationProblem(const ModelPlugin& plugin,
                                                             const ModelConfig& config,
                                                             std::shared_ptr<const Sequence> log,
                                                             const ConfigNode& cfg) {
  std::unique_ptr<CalibrationProblem> problem = plugin.CreateProblem(config, std::move(log));
  const ParameterLayout& layout = problem->layout();
  if (layout.num_free() == 0) throw Error(cfg.Where("model") + ": no parameter block is free");
  if (layout.num_free() > kMaxAutoDiffParameters) {
    throw Error(cfg.Section("model").Where("free") + ": " + std::to_string(layout.num_free()) +
                " free parameters; at most " + std::to_string(kMaxAutoDiffParameters) +
                " are supported");
  }
  return problem;
}

void EnsureParentFolder(const std::string& path) {
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  if (parent.empty()) return;
  std::error_code ec;
  std::filesystem::create_directories(parent, ec);
  if (ec) throw Error(path + ": cannot create the output folder (" + ec.message() + ")");
}

void CheckNotAnInput(const std::string& output,
                     const std::string& what,
                     const std::vector<std::string>& inputs) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path out = fs::weakly_canonical(output, ec);
  for (const std::string& input : inputs) {
    if (input.empty()) continue;
    std::error_code ec_in;
    const bool same = fs::equivalent(output, input, ec_in) ||
                      (!ec && out == fs::weakly_canonical(input, ec_in) && !ec_in);
    if (same) {
      throw Error(output + ": is also an input of this run (" + input + "); writing " + what +
                  " there would replace it; choose another output file");
    }
  }
}

// Continuation for long logs: each full-log iteration is a filter pass over
// every sample, so the first iterations, which only need to get near the
// optimum, run on the log's head instead. The full fit then starts there and
// typically needs one or two iterations; its own convergence tests decide,
// so the estimate is the full log's. Any failure of the head fit (e.g. the
// head has no rest) just leaves the usual start.
void WarmStart(const ModelChoice& model,
               const OptimizerChoice& opt,
               const Sequence& log,
               const ConfigNode& cfg,
               int threads,
               Eigen::VectorXd* x,
               std::ostream* out) {
  const int n = opt.warm_start_samples;
  if (n <= 0 || log.size() <= 4 * static_cast<long>(n)) return;
  try {
    auto head = std::make_shared<const Sequence>(log.Head(n));
    const std::unique_ptr<CalibrationProblem> problem = CreateCalibrationProblem(model, head, cfg);
    const std::unique_ptr<Objective> objective = problem->MakeObjective(opt.derivatives);
    objective->SetThreads(threads);
    Eigen::VectorXd xh = problem->layout().FreeValues();
    if (xh.size() != x->size()) return;
    opt.optimizer->set_log(nullptr);
    const FrozenWeightsSummary s =
        MinimizeWithFrozenWeights(*problem, *opt.optimizer, *objective, &xh, nullptr);
    if (!s.summary.IsConverged()) return;  // a stalled head would be a poor start
    *x = xh;
    if (out) {
      *out << "warm start: the first " << n << " samples, " << s.summary.iterations
           << " iterations in " << s.summary.wall_time_s << " s\n";
    }
  } catch (const Error& e) {
    if (out) *out << "warm start skipped (" << e.what() << ")\n";
  }
}

CalibrationOutcome Calibrate(const CalibrateRequest& request, std::ostream* log) {
  const ConfigNode cfg = request.config_text
                             ? ConfigNode::LoadString(*request.config_text, request.config_path)
                             : ConfigNode::LoadFile(request.config_path);
  const ConfigNode data = cfg.Section("data");
  LoadOptions load = ParseDataOptions(data);
  if (request.log_has_pemcal_columns) load.columns.clear();
  if (request.log) data.Accept("path");  // the log is given
  const std::string data_path = request.log
                                    ? request.log->source
                                    : ParseDataPath(data, request.config_path, request.data_path);

  const ModelChoice model = ParseModelSection(cfg.Section("model"));
  const std::string& model_name = model.name;

  const OptimizerChoice opt = ParseOptimizerSection(cfg.Section("optimizer"));
  const DerivativeMethod derivatives = opt.derivatives;
  Optimizer* optimizer = opt.optimizer.get();

  const ConfigNode output = cfg.Section("output");
  output.Accept("path");  // also when --output overrides it
  std::string output_path = request.output_path.value_or("");
  if (!request.output_path) {
    if (!output.Has("path") && request.require_output_path) {
      output.AddError("path", "missing; give the result file here or with --output FILE");
    }
    output_path = ResolveConfigPath(request.config_path, output.GetString("path", ""));
  }
  const bool want_sandwich = output.GetBool("sandwich_standard_errors", false);
  const bool accept_poor_fit = output.GetBool("accept_poor_fit", false) || request.accept_poor_fit;
  std::string calibrated_csv;
  if (output.Has("calibrated_csv")) {
    calibrated_csv = ResolveConfigPath(request.config_path, output.GetString("calibrated_csv", ""));
  }
  // The attitude outputs: filtered (causal) and RTS-smoothed.
  std::string orientation_csv, smoothed_csv;
  if (output.Has("orientation_csv")) {
    orientation_csv =
        ResolveConfigPath(request.config_path, output.GetString("orientation_csv", ""));
  }
  if (output.Has("smoothed_orientation_csv")) {
    smoothed_csv =
        ResolveConfigPath(request.config_path, output.GetString("smoothed_orientation_csv", ""));
  }
  const OrientationFrame orientation_frame =
      output.GetChoice("orientation_frame", "north_west_up", {"north_west_up", "east_north_up"}) ==
              "east_north_up"
          ? OrientationFrame::kEastNorthUp
          : OrientationFrame::kNorthWestUp;
  output.Accept("report");  // also when --report overrides it
  std::string report_path = request.report_path.value_or("");
  if (!request.report_path && output.Has("report")) {
    report_path = ResolveConfigPath(request.config_path, output.GetString("report", ""));
  }
  cfg.Accept("simulation");  // read by `pemcal simulate` from the same file
  cfg.Accept("experiment");  // read by `pemcal experiment` from the same file
  cfg.Finish();              // every configuration problem, at once, before any work
  if (!request.write_files) {
    for (std::string* path :
         {&output_path, &calibrated_csv, &orientation_csv, &smoothed_csv, &report_path}) {
      path->clear();
    }
  }

  // The outputs, before any work: writable, and none of them an input. The
  // folders are created only when the results are written.
  // A config given as text is no file an output could overwrite.
  const std::string config_file = request.config_text ? std::string() : request.config_path;
  if (!output_path.empty()) {  // empty: the result is only returned
    CheckWritable(output_path);
    CheckNotAnInput(output_path, "the result", {data_path, config_file});
  }
  if (!calibrated_csv.empty()) {
    CheckWritable(calibrated_csv);
    CheckNotAnInput(calibrated_csv, "the calibrated log", {data_path, config_file, output_path});
  }
  if (!orientation_csv.empty()) {
    CheckWritable(orientation_csv);
    CheckNotAnInput(
        orientation_csv, "the orientation", {data_path, config_file, output_path, calibrated_csv});
  }
  if (!smoothed_csv.empty()) {
    CheckWritable(smoothed_csv);
    CheckNotAnInput(smoothed_csv,
                    "the smoothed orientation",
                    {data_path, config_file, output_path, calibrated_csv, orientation_csv});
  }
  if (!report_path.empty()) {
    CheckWritable(report_path);
    CheckNotAnInput(
        report_path, "the report", {data_path, config_file, output_path, calibrated_csv});
  }

  CalibrationOutcome out;
  out.model_name = model_name;
  out.output_path = output_path;
  out.log =
      request.log ? request.log : std::make_shared<const Sequence>(LoadSequence(data_path, load));
  out.problem = CreateCalibrationProblem(model, out.log, cfg);
  const ModelPlugin* plugin = model.plugin.get();
  if (log) *log << out.problem->Preamble() << "\n";

  const int threads = EffectiveThreads(request.threads, opt.threads);
  Eigen::VectorXd x = out.problem->layout().FreeValues();
  WarmStart(model, opt, *out.log, cfg, threads, &x, log);
  // model.free: auto: the blocks the recording supports, by likelihood-ratio
  // tests from the configured base (optimizers/model_selection.h); the
  // calibration below is then the selected model's, from its estimate.
  const SelectionPlan plan = plugin->Selection(*model.config);
  if (plan.enabled) {
    const SelectionProblemFactory factory = [&](const std::vector<std::string>& free,
                                                const Eigen::VectorXd* from,
                                                Eigen::VectorXd* start) {
      const std::unique_ptr<ModelConfig> c =
          plugin->WithFreeBlocks(*model.config, free, from, start);
      if (!c) throw Error(cfg.Section("model").Where("free") + ": the model cannot select blocks");
      return CreateCalibrationProblem(*plugin, *c, out.log, cfg);
    };
    out.selection = SelectModel(plan, factory, *optimizer, derivatives, threads, &x, log);
    out.selection_level = plan.level;
    if (out.selection.problem) {
      out.problem = std::move(out.selection.problem);
      x = out.selection.x;
    }
  }
  const ParameterLayout& layout = out.problem->layout();
  const std::unique_ptr<Objective> objective = out.problem->MakeObjective(derivatives);
  objective->SetThreads(threads);
  optimizer->set_log(log);
  // One minimisation, or several with refrozen robust weights / motion mask.
  const FrozenWeightsSummary refit =
      MinimizeWithFrozenWeights(*out.problem, *optimizer, *objective, &x, log);
  out.summary = refit.summary;
  if (log) *log << out.summary.BriefReport() << "\n";
  if (!out.summary.IsUsable()) {
    const bool options = out.summary.termination == TerminationType::kInvalidOptions;
    throw Error(data_path + ": no usable estimate: " + ToString(out.summary.termination) + " (" +
                    out.summary.message + "); no result file was written",
                options ? 2 : kExitNumericalFailure);
  }
  const bool converged = out.summary.IsConverged();
  out.theta = layout.Expand(x);

  // Uncertainty from the Fisher information at the estimate (autodiff; the
  // autodiff objective remembers it when the optimizer ended there).
  std::unique_ptr<Objective> autodiff_for_fisher;
  if (derivatives != DerivativeMethod::kAutoDiff) {
    autodiff_for_fisher = out.problem->MakeObjective(DerivativeMethod::kAutoDiff);
    autodiff_for_fisher->SetThreads(threads);
  }
  const Objective& exact = autodiff_for_fisher ? *autodiff_for_fisher : *objective;
  double cost;
  Eigen::VectorXd g;
  if (!exact.Evaluate(x, &cost, &g, &out.fisher)) {
    throw Error(data_path + ": the Fisher information cannot be evaluated at the estimate",
                kExitNumericalFailure);
  }
  const std::vector<std::string> entries = layout.FreeEntryNames();
  out.identifiability = AnalyzeIdentifiability(out.fisher, entries);
  // The verdict and the standard errors are statements about the optimum:
  // a fit that stopped elsewhere gets neither (docs/theory.md section 5.4).
  if (!converged) out.identifiability.identifiable = false;
  out.fisher_invertible = converged && out.identifiability.identifiable;
  out.covariance = out.identifiability.covariance;
  out.diagnostics = out.problem->DiagnoseChannels(out.theta);
  // Taken before the sandwich's bread, which refreezes the weights at nearby
  // points (and at the estimate again, to a tighter tolerance than the fit's).
  const std::vector<NamedValue> extras = out.problem->Extras();

  // Sandwich standard errors (docs/theory.md section 5.6): for fits with
  // theta-dependent frozen weights by default, where the Fisher standard
  // errors assume the Gaussian model the weights stand in for, and on
  // request for any other. Bread: the derivative of the refrozen gradient
  // when the weights depend on theta, else the Fisher information.
  Eigen::MatrixXd sandwich;
  std::string sandwich_bread;
  const bool refrozen = out.problem->HasSmoothWeights();
  if (out.fisher_invertible && (refrozen || want_sandwich)) {
    Eigen::MatrixXd J, bread;
    if (exact.ScoreOuterProduct(x, &J)) {
      if (refrozen && RefrozenGradientJacobian(*out.problem, exact, x, &bread)) {
        sandwich = GeneralSandwich(bread, J);
        sandwich_bread = "refrozen_gradient";
      } else if (!refrozen) {
        sandwich = SandwichCovariance(out.fisher, J);
        sandwich_bread = "fisher";
      }
    }
    if (sandwich_bread.empty() && log) {
      *log << "warning: the sandwich standard errors cannot be evaluated at the estimate\n";
    }
  }

  YamlTree result;
  result.Set("pemcal_result", 1.0);
  result.Set("model", model_name);
  result.Set("optimizer", optimizer->name());
  result.Set("status", ToString(out.summary.termination));
  result.Set("message", out.summary.message);
  result.Set("iterations", static_cast<double>(out.summary.iterations));
  result.Set("cost", out.summary.final_cost);
  result.Set("scaled_gradient", out.summary.scaled_gradient);
  result.Set("scaled_gradient_tolerance", out.summary.scaled_gradient_tolerance);
  result.Set("samples", static_cast<double>(out.log->size()));
  const double period = out.log->MedianPeriod();
  result.Set("sample_rate_hz", period > 0 ? 1.0 / period : 0.0);
  result.Set("data", data_path);
  // How the log was read (units, columns), for `apply` on another log.
  for (const auto& [key, text] : DataFormatEntries(load)) result.Set("data_format." + key, text);
  result.Set("data_format.gap_factor", load.gap_factor);
  result.SetAll("", extras);
  if (plan.enabled) {
    const SelectionResult& sel = out.selection;
    result.Set("model_selection.level", out.selection_level);
    result.Set("model_selection.base_cost", sel.base_cost);
    if (sel.samples > 1)
      result.Set("model_selection.bic_samples", static_cast<double>(sel.samples));
    result.SetStrings("model_selection.selected", sel.free);
    for (std::size_t i = 0; i < sel.steps.size(); ++i) {
      const SelectionStep& st = sel.steps[i];
      const std::string key = "model_selection.candidate_" + std::to_string(i + 1);
      result.Set(key + ".block", st.candidate);
      result.Set(key + ".dof", static_cast<double>(st.dof));
      if (std::isfinite(st.statistic)) {
        result.Set(key + (st.screened ? ".predicted_statistic_2dV" : ".statistic_2dV"),
                   st.statistic);
      }
      result.Set(key + ".chi2_quantile", st.chi2_quantile);
      if (sel.samples > 1) result.Set(key + ".bic_penalty", st.bic_penalty);
      result.Set(key + ".threshold", st.threshold);
      result.SetBool(key + ".kept", st.kept);
      if (st.screened) result.SetBool(key + ".decided_without_a_fit", true);
      result.Set(key + ".reason", st.reason);
    }
  }
  if (out.problem->MaxOuterIterations() > 0) {
    result.Set("robust.outer_iterations", static_cast<double>(refit.outer_iterations));
    result.SetBool("robust.weights_converged", refit.weights_converged);
  }
  const std::vector<NamedValue> reported = out.problem->Report(out.theta);
  result.SetAll("parameters", reported);
  // Each reported value's unit: its own, else its parameter block's.
  for (const NamedValue& v : reported) {
    std::string unit = v.unit;
    if (unit.empty()) {
      const ParameterBlock* block = layout.Find(v.name);
      unit = block == nullptr || block->unit.empty() ? "1" : block->unit;
    }
    result.Set("units." + v.name, unit);
  }
  result.SetMap("standard_errors");
  if (out.fisher_invertible)
    result.SetAll("standard_errors", StandardErrors(layout, out.covariance));
  if (!sandwich_bread.empty() && sandwich.allFinite()) {
    result.SetAll("standard_errors_sandwich", StandardErrors(layout, sandwich));
  }

  // Identifiability verdict (framework/identifiability.h).
  const IdentifiabilityReport& id = out.identifiability;
  result.SetBool("identifiability.identifiable", id.identifiable);
  result.SetBool("identifiability.assessed", converged);
  if (!converged) {
    result.Set("identifiability.reason",
               "not assessed: the optimizer stopped (" + ToString(out.summary.termination) +
                   ") before the scaled gradient reached its tolerance");
  }
  result.Set("identifiability.threshold", id.threshold);
  const int shown = std::min<int>(5, id.eigenvalues.size());
  result.Set("identifiability.smallest_scaled_eigenvalues",
             NamedValue{"", shown, 1, id.eigenvalues.head(shown)});
  for (std::size_t w = 0; w < id.weak.size(); ++w) {
    const std::string key = "identifiability.weak_direction_" + std::to_string(w + 1);
    std::vector<std::string> names;
    for (const auto& [name, loading] : id.weak[w].involved) names.push_back(name);
    result.Set(key + ".scaled_eigenvalue", id.weak[w].eigenvalue);
    result.SetStrings(key + ".parameters", names);
    result.Set(key + ".advice", out.problem->Advice(names));
  }
  // The free entries' correlation matrix and the Fisher information itself.
  const int n = static_cast<int>(entries.size());
  result.SetStrings("uncertainty.free_parameters", entries);
  auto flat = [](const Eigen::MatrixXd& m) {
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> r = m;
    return Eigen::VectorXd(Eigen::Map<Eigen::VectorXd>(r.data(), r.size()));
  };
  result.Set("uncertainty.correlation", NamedValue{"", n, n, flat(id.correlation)});
  result.Set("uncertainty.fisher_information", NamedValue{"", n, n, flat(out.fisher)});
  if (!sandwich_bread.empty()) result.Set("uncertainty.sandwich_bread", sandwich_bread);

  // Channel 0's figures directly under diagnostics (as for a one-model
  // filter), every other channel's under diagnostics.<its name>.
  for (std::size_t j = 0; j < out.diagnostics.size(); ++j) {
    const Diagnostics& d = out.diagnostics[j];
    const std::string key = j == 0 ? "diagnostics." : "diagnostics." + d.channel + ".";
    if (j > 0) result.Set(key + "samples", static_cast<double>(d.samples));
    result.Set(key + "mean_nis", d.mean_nis);
    result.Set(key + "expected_mean_nis", static_cast<double>(d.measurement_dim));
    result.Set(key + "fraction_nis_above_chi2_999", d.fraction_above_999);
    // Lags in samples of this channel's innovations, spanning 10-100 ms
    // (framework/model_fit.h); earlier versions wrote the figure of lags
    // 1-10 as max_autocorrelation_lags_1_10.
    result.Set(key + "max_autocorrelation", d.max_autocorrelation);
    result.Set(key + "autocorrelation_lags",
               NamedValue{"", 3, 1, Eigen::Vector3d(d.min_lag, d.max_lag, d.lag_step)});
    result.Set(key + "autocorrelation_bound", d.autocorrelation_bound);
  }
  out.model_fit = AssessModelFit(out.diagnostics);
  const ModelFit& fit = out.model_fit;
  out.poor_fit_accepted = fit.poor && accept_poor_fit;
  result.Set("diagnostics.model_fit.verdict", fit.poor ? "poor" : "good");
  if (fit.poor) {
    result.Set("diagnostics.model_fit.reason", fit.reason);
    result.Set("diagnostics.model_fit.to_try", out.problem->MisfitAdvice());
    result.SetBool("diagnostics.model_fit.accepted", out.poor_fit_accepted);
  }
  // The model's own checks of the calibration (the IMU models' rest norms).
  result.SetAll("diagnostics", out.problem->FitChecks(out.theta));
  result.Set("diagnostics.gradient_max_norm", out.summary.gradient_max_norm);
  result.Set("diagnostics.optimizer_time_s", out.summary.wall_time_s);
  // The cost V at the start and after every iteration of each minimisation,
  // in the order run (the report's convergence figure).
  auto history = [&](const std::string& key, const std::vector<double>& costs) {
    if (costs.empty()) return;
    result.Set("cost_per_iteration." + key,
               NamedValue{"",
                          static_cast<int>(costs.size()),
                          1,
                          Eigen::Map<const Eigen::VectorXd>(costs.data(), costs.size())});
  };
  if (plan.enabled) {
    history("selection_base", out.selection.base_costs);
    for (std::size_t i = 0; i < out.selection.steps.size(); ++i) {
      history("selection_candidate_" + std::to_string(i + 1), out.selection.steps[i].costs);
    }
  }
  history("fit", out.summary.CostHistory());
  // What `pemcal report` needs to run the filter at this estimate again:
  // the configuration, the free blocks and the full parameter vector.
  result.Set("reproduce.config", request.config_path);
  std::vector<std::string> free_blocks;
  for (const ParameterBlock& b : layout.blocks()) {
    if (b.free) free_blocks.push_back(b.name);
  }
  result.SetStrings("reproduce.free_blocks", free_blocks);
  // At 17 significant digits (the rest of the file has 12), so that the
  // cost there is the result's to the last bits.
  std::vector<std::string> theta_text;
  for (int i = 0; i < out.theta.size(); ++i) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.17g", out.theta[i]);
    theta_text.push_back(buf);
  }
  result.SetStrings("reproduce.theta", theta_text);
  if (log && !converged) {
    *log << "warning: the fit did not converge (" << ToString(out.summary.termination)
         << "): " << out.summary.message << ".\n  The result holds the point where the "
         << "optimizer stopped, without standard errors or an identifiability verdict. To try: "
         << (out.summary.termination == TerminationType::kMaxIterations
                 ? "raise optimizer.max_iterations, or "
                 : "")
         << "free fewer blocks (model.free), or start closer (model.initial).\n";
  }
  if (log && converged && !id.identifiable) {
    *log << "warning: the estimate is not identifiable from this recording:\n";
    std::string previous_advice;
    for (std::size_t w = 0; w < id.weak.size(); ++w) {
      std::vector<std::string> names;
      std::string list;
      for (const auto& [name, loading] : id.weak[w].involved) {
        names.push_back(name);
        list += (list.empty() ? "" : ", ") + name;
      }
      const std::string advice = out.problem->Advice(names);
      *log << "  weak direction " << w + 1 << " (scaled eigenvalue " << id.weak[w].eigenvalue
           << "): " << list
           << "\n    to fix it: " << (advice == previous_advice ? std::string("as above") : advice)
           << "\n";
      previous_advice = advice;
    }
  }
  const std::string calibrated = plugin->CalibratedOutput();
  out.result_yaml =
      result.Emit("pemcal calibration result (schema version 1)." +
                  (calibrated.empty() ? std::string() : " Calibrated " + calibrated + "."));
  // Every output is made before any is written.
  const ConfigNode written =
      ConfigNode::LoadString(out.result_yaml, output_path.empty() ? "result" : output_path);
  const std::string report_html =
      report_path.empty()
          ? std::string()
          : BuildReportHtml(written, *out.problem, out.theta, out.diagnostics.front(), *out.log);
  const auto attitude_text =
      [&](const std::string& path, AttitudeEstimate estimate, const char* key) {
        if (path.empty()) return std::string();
        std::vector<AttitudeSample> attitude;
        if (!out.problem->Attitude(out.theta, estimate, &attitude)) {
          throw Error(cfg.Section("output").Where(key) + ": the model '" + model_name +
                      "' gives no attitude at its estimate");
        }
        return OrientationCsv(attitude, orientation_frame);
      };
  const std::string orientation_text =
      attitude_text(orientation_csv, AttitudeEstimate::kFiltered, "orientation_csv");
  const std::string smoothed_text =
      attitude_text(smoothed_csv, AttitudeEstimate::kSmoothed, "smoothed_orientation_csv");
  if (!calibrated_csv.empty()) {
    SaveSequence(plugin->Apply(written.Section("parameters"), *out.log), calibrated_csv);
  }
  if (!orientation_csv.empty()) WriteFileAtomically(orientation_csv, orientation_text);
  if (!smoothed_csv.empty()) WriteFileAtomically(smoothed_csv, smoothed_text);
  if (!output_path.empty()) {
    WriteFileAtomically(output_path, out.result_yaml);
    if (log) *log << "result written to " << output_path << "\n";
  }
  if (!report_path.empty()) {
    WriteFileAtomically(report_path, report_html);
    if (log) *log << "report written to " << report_path << "\n";
  }
  // What was calibrated and what to run next, from the result as written.
  if (log) *log << SummaryText(SummarizeResult(written, output_path, report_path));
  // Last, where it is seen: why a converged fit exits 7 (exit_status.h).
  if (log && fit.poor) {
    *log << PoorFitText(converged, out.poor_fit_accepted, fit.reason, out.problem->MisfitAdvice());
  }
  return out;
}

std::string OrientationCsv(const std::vector<AttitudeSample>& attitude, OrientationFrame frame) {
  // East-north-up from north-west-up: a turn of +90 deg about z
  // (east = -west, north = north, up = up).
  const Eigen::Quaterniond to_frame =
      frame == OrientationFrame::kEastNorthUp
          ? Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()))
          : Eigen::Quaterniond::Identity();
  const Eigen::Matrix3d C = to_frame.toRotationMatrix();
  std::string out = "t,qw,qx,qy,qz,sd_x_deg,sd_y_deg,sd_z_deg\n";
  out.reserve(out.size() + attitude.size() * 96);
  char line[256];
  for (const AttitudeSample& a : attitude) {
    Eigen::Quaterniond q = to_frame * a.q;
    if (q.w() < 0) q.coeffs() = -q.coeffs();  // one of the two signs, w >= 0
    const Eigen::Vector3d sd =
        (C * a.covariance * C.transpose()).diagonal().cwiseMax(0.0).cwiseSqrt() * 180.0 / M_PI;
    std::snprintf(line,
                  sizeof line,
                  "%.6f,%.9f,%.9f,%.9f,%.9f,%.6g,%.6g,%.6g\n",
                  a.t,
                  q.w(),
                  q.x(),
                  q.y(),
                  q.z(),
                  sd.x(),
                  sd.y(),
                  sd.z());
    out += line;
  }
  return out;
}

}  // namespace pemcal
