// `pemcal report RESULT.yaml --output REPORT.html` and `calibrate --report`:
// one self-contained HTML page with what a reviewer of a calibration looks
// at (README, "The report"):
//   - the headline box (report_sections.h): the calibrated blocks with
//     standard errors and units, the verdicts in words, the rest norms;
//   - the summary (status, verdicts, filter consistency) with why the
//     model-fit verdict is what it is and, with model.free: auto, the table
//     of candidate blocks;
//   - the model's own figures (accgyro: samples against the sphere of
//     radius g in three projections, the norm over time with the rests, the
//     same near g);
//   - NIS over time with its chi-square band, the cost per iteration;
//   - the parameters with their units and standard errors (and when those
//     can be trusted), the correlations of the free parameters, the
//     identifiability eigenvalues and weak directions;
//   - what to do next: the commands, and what to change when a verdict is not ok.
// Figures are SVG written here (framework/svg_plot.h), not a plotting
// library: no run-time dependency, the same output from the command line,
// the installed package and the Python module, and a file whose size is
// bounded by its pixels rather than by the log's length.
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <memory>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "apps/pemcal/commands.h"
#include "apps/pemcal/report_sections.h"
#include "apps/pemcal/result_nodes.h"
#include "framework/atomic_file.h"
#include "framework/error.h"
#include "framework/html_report.h"
#include "framework/identifiability.h"
#include "framework/statistics.h"
#include "framework/svg_plot.h"

namespace pemcal {
namespace {

using result_nodes::Find;
using result_nodes::Fmt;
using result_nodes::kNaN;
using result_nodes::Leaves;
using result_nodes::Numbers;
using result_nodes::Root;
using result_nodes::Split;
using result_nodes::ValueText;

void SummaryTable(const ConfigNode& result, HtmlReport* page) {
  auto text = [&](const char* key) { return result.GetString(key, "-"); };
  auto number = [&](const char* key) {
    return result.Has(key) ? Fmt(result.GetDouble(key, kNaN, -HUGE_VAL, HUGE_VAL)) : "-";
  };
  const ConfigNode id = result.Section("identifiability");
  const ConfigNode diag = result.Section("diagnostics");
  std::vector<std::pair<std::string, std::string>> rows = {
      {"model", text("model")},
      {"optimizer", text("optimizer")},
      {"status", text("status") + ": " + text("message")},
      {"iterations (final fit)", number("iterations")},
      {"cost V (negative log-likelihood)", number("cost")},
      {"scaled gradient / tolerance",
       number("scaled_gradient") + " / " + number("scaled_gradient_tolerance")},
      {"log", text("data")},
      {"samples, sample rate [Hz]", number("samples") + ", " + number("sample_rate_hz")},
      {"identifiable", id.GetBool("identifiable", false) ? "yes" : "no"},
  };
  if (id.Has("reason")) rows.push_back({"identifiability", id.GetString("reason", "")});
  if (diag.Has("mean_nis")) {
    rows.push_back({"mean NIS / expected",
                    Fmt(diag.GetDouble("mean_nis", kNaN, -HUGE_VAL, HUGE_VAL), 4) + " / " +
                        Fmt(diag.GetDouble("expected_mean_nis", kNaN, -HUGE_VAL, HUGE_VAL))});
    rows.push_back(
        {"share of NIS above chi2 0.999 (expect 0.001)",
         Fmt(diag.GetDouble("fraction_nis_above_chi2_999", kNaN, -HUGE_VAL, HUGE_VAL), 3)});
    // Results of earlier versions have the figure of lags 1-10 under its old key.
    const bool windowed = diag.Has("max_autocorrelation");
    std::string lags = "lags 1-10";
    if (windowed && diag.Has("autocorrelation_lags")) {
      const Eigen::VectorXd w = diag.GetVector("autocorrelation_lags", Eigen::VectorXd(), 3);
      if (w.size() == 3) {
        lags = "lags " + Fmt(w[0]) + "-" + Fmt(w[1]) + (w[2] > 1 ? " every " + Fmt(w[2]) : "") +
               " (10-100 ms)";
      }
    }
    rows.push_back(
        {"largest autocorrelation, " + lags + " / bound",
         Fmt(diag.GetDouble(windowed ? "max_autocorrelation" : "max_autocorrelation_lags_1_10",
                            kNaN,
                            -HUGE_VAL,
                            HUGE_VAL),
             3) +
             " / " + Fmt(diag.GetDouble("autocorrelation_bound", kNaN, -HUGE_VAL, HUGE_VAL), 3)});
  }
  const ConfigNode fit = diag.Section("model_fit");
  if (fit.IsDefined()) {
    rows.push_back({"model fit",
                    fit.GetString("verdict", "-") +
                        (fit.Has("reason") ? ": " + fit.GetString("reason", "") : "")});
    if (fit.Has("to_try")) rows.push_back({"to try", fit.GetString("to_try", "")});
  }
  page->KeyValues("summary", rows);
}

void SelectionTable(const ConfigNode& result, HtmlReport* page) {
  const YAML::Node sel = Root(result, "model_selection");
  if (!sel.IsMap()) return;
  page->Heading("Model selection", "model-selection");
  page->Paragraph(
      "Each candidate block was added to the model kept so far and kept when its fit converged, "
      "it is identifiable, and the likelihood-ratio statistic 2 dV exceeds the threshold: the "
      "chi-square quantile of its degrees of freedom at level " +
      Fmt(result.Section("model_selection").GetDouble("level", kNaN, 0, 1)) +
      ", or BIC's penalty dof ln n where it is larger (n the measurement samples).");
  std::vector<std::vector<std::string>> rows;
  for (int i = 1;; ++i) {
    const YAML::Node c = Find(sel, {"candidate_" + std::to_string(i)});
    if (!c.IsDefined()) break;
    auto get = [&](const char* key) {
      const YAML::Node v = Find(c, {key});
      return v.IsDefined() ? ValueText(v) : std::string("-");
    };
    const bool predicted = Find(c, {"predicted_statistic_2dV"}).IsDefined();
    rows.push_back(
        {get("block"),
         get("dof"),
         predicted ? get("predicted_statistic_2dV") + " (predicted)" : get("statistic_2dV"),
         get("chi2_quantile"),
         get("bic_penalty"),
         get("kept") == "true" ? "kept" : "not kept",
         get("reason")});
  }
  page->Table("selection",
              {"block", "dof", "2 dV", "chi2 quantile", "BIC penalty", "decision", "reason"},
              rows);
}

ReportFigure NisFigure(const Diagnostics& d, const Sequence& log) {
  const int m = d.measurement_dim;
  const double lo = ChiSquareQuantile(0.025, m), hi = ChiSquareQuantile(0.975, m);
  ReportFigure fig{"nis", "Normalised innovation squared over time", "", {}};
  fig.caption =
      "NIS = e^T S^-1 e of every innovation at the estimate (grey) and its 1 s moving "
      "mean (red). A filter whose model and noise fit the log has NIS ~ chi-square(" +
      std::to_string(m) + "): mean " + std::to_string(m) +
      ", 95 % of the samples inside the shaded band [" + Fmt(lo, 3) + ", " + Fmt(hi, 3) +
      "]. Stretches far above it show where the model does not describe the log.";
  PlotPanel p = PlotPanel::Titled("NIS", "t [s]", "NIS", true);
  p.band_low = lo;
  p.band_high = hi;
  p.band_label = "chi2 95 % band";
  p.lines = {{static_cast<double>(m), "expected mean"},
             {ChiSquareQuantile(0.999, m), "chi2 0.999 quantile"}};
  PlotSeries dots{"NIS per sample", 7, PlotSeries::Mark::kDots, {}, {}};
  dots.dot_cell = 4.0;  // a cloud over the whole log: its density, not each dot
  PlotSeries mean{"1 s moving mean", 3, PlotSeries::Mark::kLine, {}, {}};
  const int n = static_cast<int>(d.nis.size());
  const double period = log.MedianPeriod();
  const int half = period > 0 ? std::max(1, static_cast<int>(std::lround(0.5 / period))) : 1;
  std::vector<double> prefix(n + 1, 0.0);
  for (int i = 0; i < n; ++i) prefix[i + 1] = prefix[i] + d.nis[i];
  for (int i = 0; i < n; ++i) {
    const int k = d.nis_sample[i];
    if (k < 0 || k >= log.size()) continue;
    dots.x.push_back(log.t[k]);
    dots.y.push_back(d.nis[i]);
    const int a = std::max(0, i - half), b = std::min(n, i + half + 1);
    mean.x.push_back(log.t[k]);
    mean.y.push_back((prefix[b] - prefix[a]) / (b - a));
  }
  p.series = {std::move(dots), std::move(mean)};
  fig.panels.push_back(std::move(p));
  return fig;
}

// V - min V per iteration of every minimisation, in the order run.
bool CostFigure(const ConfigNode& result, ReportFigure* fig) {
  const YAML::Node history = Root(result, "cost_per_iteration");
  if (!history.IsMap()) return false;
  std::vector<std::pair<std::string, std::vector<double>>> stages;
  double floor_cost = HUGE_VAL;
  for (const auto& kv : history) {
    const std::string key = kv.first.as<std::string>();
    std::vector<double> costs = Numbers(kv.second, result.Where("cost_per_iteration." + key));
    for (double c : costs) {
      if (std::isfinite(c)) floor_cost = std::min(floor_cost, c);
    }
    std::string label = key == "fit" ? "final fit" : key == "selection_base" ? "base model" : key;
    const std::string prefix = "selection_candidate_";
    if (key.rfind(prefix, 0) == 0) {
      // cost_per_iteration.selection_candidate_N <-> model_selection.candidate_N
      const YAML::Node block = Find(Root(result, "model_selection"),
                                    {key.substr(std::string("selection_").size()), "block"});
      label = "+ " + (block.IsDefined() ? block.Scalar() : key.substr(prefix.size()));
    }
    stages.push_back({label, std::move(costs)});
  }
  if (stages.empty() || !std::isfinite(floor_cost)) return false;
  *fig = {"cost",
          "Cost per iteration",
          "V - min V (+0.001, so that the minimum shows on the log axis) at the start and after "
          "every iteration of each minimisation, in the order run: the base model and each "
          "candidate of the model selection, then the final fit. Costs of nested models of one "
          "log are comparable; a candidate starts where the kept model ended.",
          {}};
  PlotPanel p = PlotPanel::Titled(
      "convergence", "iteration (all minimisations, in order)", "V - min V + 0.001", true);
  int x0 = 0;
  int color = 0;
  for (const auto& [label, costs] : stages) {
    PlotSeries line{label, color, PlotSeries::Mark::kLine, {}, {}};
    for (std::size_t i = 0; i < costs.size(); ++i) {
      line.x.push_back(x0 + static_cast<double>(i));
      line.y.push_back(costs[i] - floor_cost + 1e-3);
    }
    PlotSeries dots = line;
    dots.label.clear();
    dots.mark = PlotSeries::Mark::kDots;
    p.series.push_back(std::move(line));
    p.series.push_back(std::move(dots));
    x0 += static_cast<int>(costs.size()) - 1;
    color = (color + 1) % 7;  // palette entry 7 (grey) is the NIS dots'
  }
  fig->panels.push_back(std::move(p));
  return true;
}

bool UncertaintyFigures(const ConfigNode& result, HtmlReport* page) {
  const ConfigNode u = result.Section("uncertainty");
  if (!u.Has("free_parameters") || !u.Has("fisher_information")) return false;
  const std::vector<std::string> names = u.GetStringList("free_parameters");
  const int n = static_cast<int>(names.size());
  const std::vector<double> f = Numbers(u.Raw("fisher_information"), u.Where("fisher_information"));
  if (n == 0 || static_cast<int>(f.size()) != n * n) {
    throw Error(u.Where("fisher_information") + ": expected a " + std::to_string(n) + " x " +
                std::to_string(n) + " matrix (one row per free parameter)");
  }
  const Eigen::MatrixXd fisher =
      Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
          f.data(), n, n);
  const IdentifiabilityReport id = AnalyzeIdentifiability(fisher, names);

  Eigen::MatrixXd correlation = id.correlation;
  if (u.Has("correlation")) {
    const std::vector<double> c = Numbers(u.Raw("correlation"), u.Where("correlation"));
    if (static_cast<int>(c.size()) == n * n) {
      correlation =
          Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
              c.data(), n, n);
    }
  }
  page->SvgFigure("correlation",
                  "Correlations of the free parameters",
                  "From the inverse Fisher information at the estimate (red +1, blue -1; grey: "
                  "not defined, the information is singular). Hover a cell for its pair and value.",
                  RenderCorrelationSvg(names, correlation, "correlation-1"));

  ReportFigure eig{"eigenvalues",
                   "Identifiability: eigenvalues of the scaled Fisher information",
                   "Eigenvalues of the Fisher information scaled to unit diagonal, smallest "
                   "first. A value below the threshold " +
                       Fmt(id.threshold) +
                       " is a direction the recording does not determine (a weak direction, "
                       "listed below with what to record). Non-positive values are not drawn.",
                   {}};
  PlotPanel p = PlotPanel::Titled("scaled eigenvalues", "index (ascending)", "eigenvalue", true);
  p.lines = {{id.threshold, "threshold"}};
  PlotSeries dots{"eigenvalue", 0, PlotSeries::Mark::kDots, {}, {}};
  for (int i = 0; i < id.eigenvalues.size(); ++i) {
    dots.x.push_back(i + 1);
    dots.y.push_back(id.eigenvalues[i]);
  }
  PlotSeries line = dots;
  line.label.clear();
  line.mark = PlotSeries::Mark::kLine;
  p.series = {std::move(line), std::move(dots)};
  eig.panels.push_back(std::move(p));
  page->Figure(eig, 560, 300);

  std::vector<std::vector<std::string>> rows;
  const YAML::Node idn = Root(result, "identifiability");
  for (int w = 1;; ++w) {
    const YAML::Node d = Find(idn, {"weak_direction_" + std::to_string(w)});
    if (!d.IsDefined()) break;
    auto get = [&](const char* key) {
      const YAML::Node v = Find(d, {key});
      return v.IsDefined() ? ValueText(v) : std::string("-");
    };
    rows.push_back({std::to_string(w), get("scaled_eigenvalue"), get("parameters"), get("advice")});
  }
  if (rows.empty()) {
    page->Paragraph("No weak direction: every eigenvalue is above the threshold.", "note");
  } else {
    page->Table("weak-directions",
                {"weak direction", "scaled eigenvalue", "parameters", "to fix it"},
                rows);
  }
  return true;
}

std::string BuildPage(const ConfigNode& result,
                      const CalibrationProblem& problem,
                      const Eigen::VectorXd& theta,
                      const Diagnostics& d,
                      const Sequence& log);

}  // namespace

std::string BuildReportHtml(const ConfigNode& result,
                            const CalibrationProblem& problem,
                            const Eigen::VectorXd& theta,
                            const Diagnostics& diagnostics,
                            const Sequence& log) {
  try {
    return BuildPage(result, problem, theta, diagnostics, log);
  } catch (const YAML::Exception& e) {
    // A result file edited into something else (a map key that is not a
    // name, a list where a number belongs).
    throw Error(result.source() + ": cannot be read as a result: " + e.what());
  }
}

namespace {

std::string BuildPage(const ConfigNode& result,
                      const CalibrationProblem& problem,
                      const Eigen::VectorXd& theta,
                      const Diagnostics& d,
                      const Sequence& log) {
  HtmlReport page("pemcal calibration report: " + result.GetString("model", "?") + " model, " +
                  result.GetString("status", "?"));
  page.Paragraph("Log: " + result.GetString("data", "-") + " (" + std::to_string(log.size()) +
                     " samples, " + Fmt(log.size() ? log.t.back() - log.t.front() : 0.0, 4) +
                     " s). The figures that need the filter are computed at the estimate.",
                 "note");
  const std::string status = result.GetString("status", "");
  if (status != "converged") {
    page.Paragraph("The fit did not converge (" + status +
                       "): the estimate is where the optimizer stopped, without standard errors "
                       "or an identifiability verdict.",
                   "warn");
  }
  const ResultSummary summary = SummarizeResult(result, result.source(), "(this report)");
  HeadlineBox(summary, &page);
  page.Heading("Summary", "summary-heading");
  SummaryTable(result, &page);
  ModelFitParagraph(result, &page);
  SelectionTable(result, &page);

  page.Heading("Data and fit", "figures");
  for (const ReportFigure& fig : problem.Figures(theta)) {
    page.Figure(fig, fig.panels.size() > 1 ? 376 : 1140, fig.panels.size() > 1 ? 376 : 300);
  }
  if (!d.nis.empty()) page.Figure(NisFigure(d, log), 1140, 300);
  ReportFigure cost;
  if (CostFigure(result, &cost)) page.Figure(cost, 1140, 280);

  page.Heading("Parameters", "parameters-heading");
  ParameterTable(result, &page);
  StandardErrorParagraph(result, &page);
  page.Heading("Uncertainty and identifiability", "uncertainty");
  if (!UncertaintyFigures(result, &page)) {
    page.Paragraph("The result holds no Fisher information (uncertainty section).", "note");
  }
  NextStepsSection(summary, &page);
  result.ThrowIfErrors();
  return page.Html();
}

}  // namespace

RebuiltProblem RebuildProblem(const ConfigNode& result,
                              const std::optional<std::string>& config_arg,
                              const std::string& data_path,
                              const std::string& output_path,
                              const char* output_role) {
  const ConfigNode reproduce = result.Section("reproduce");
  if (!reproduce.IsDefined()) {
    throw Error(result.Where("reproduce") +
                ": missing (the result predates reports); calibrate again, or use "
                "`pemcal calibrate CONFIG --report FILE`");
  }
  RebuiltProblem out;
  out.config_path = config_arg.value_or(reproduce.GetString("config", ""));
  const std::vector<std::string> free = reproduce.GetStringList("free_blocks");
  if (!reproduce.Has("theta")) reproduce.AddError("theta", "missing");
  const std::vector<double> theta_values =
      reproduce.Has("theta") ? Numbers(reproduce.Raw("theta"), reproduce.Where("theta"))
                             : std::vector<double>();
  if (data_path.empty()) result.AddError("data", "missing; give the log with --data FILE");
  result.ThrowIfErrors();
  if (out.config_path.empty() || !std::filesystem::exists(out.config_path)) {
    throw Error((config_arg ? std::string("--config") : reproduce.Where("config")) + ": '" +
                out.config_path +
                "' not found; give the configuration the result was calibrated with by --config "
                "FILE");
  }

  const ConfigNode cfg = ConfigNode::LoadFile(out.config_path);
  const LoadOptions load = ParseDataOptions(cfg.Section("data"));
  const ModelChoice model = ParseModelSection(cfg.Section("model"));
  for (const char* key : {"optimizer", "output", "simulation", "compare"}) cfg.Accept(key);
  cfg.Finish();
  if (model.name != result.GetString("model", "")) {
    throw Error(cfg.Section("model").Where("name") + ": model '" + model.name +
                "', but the result is of model '" + result.GetString("model", "") + "'");
  }
  CheckWritable(output_path);
  CheckNotAnInput(output_path, output_role, {result.source(), data_path, out.config_path});

  out.log = std::make_shared<const Sequence>(LoadSequence(data_path, load));
  const std::unique_ptr<ModelConfig> with_free =
      model.plugin->WithFreeBlocks(*model.config, free, nullptr, nullptr);
  out.problem =
      CreateCalibrationProblem(*model.plugin, with_free ? *with_free : *model.config, out.log, cfg);
  const ParameterLayout& layout = out.problem->layout();
  if (static_cast<int>(theta_values.size()) != layout.size()) {
    throw Error(reproduce.Where("theta") + ": " + std::to_string(theta_values.size()) +
                " values; the model of " + out.config_path + " has " +
                std::to_string(layout.size()) + " parameters");
  }
  out.theta = Eigen::Map<const Eigen::VectorXd>(theta_values.data(), theta_values.size());
  // Data weights that depend on theta (robust losses, a calibrated motion
  // mask, the magnetometer's disturbance gate) are recomputed at the estimate.
  out.refrozen = out.problem->MaxOuterIterations() > 0;
  if (out.refrozen) out.problem->Refreeze(out.theta);
  return out;
}

void ReportCommand(const ReportRequest& request, std::ostream* log) {
  const ConfigNode result = ConfigNode::LoadFile(request.result_path);
  const std::unique_ptr<ModelPlugin> result_plugin = ResultModel(result);
  const std::string data_path = request.data_path.value_or(result.GetString("data", ""));
  const double expected_cost = result.GetDouble("cost", kNaN, -HUGE_VAL, HUGE_VAL);
  RebuiltProblem rebuilt =
      RebuildProblem(result, request.config_path, data_path, request.output_path, "the report");
  const CalibrationProblem* problem = rebuilt.problem.get();
  const Eigen::VectorXd& theta = rebuilt.theta;
  const std::string& config_path = rebuilt.config_path;
  const Sequence* seq = rebuilt.log.get();
  // The fit ended with weights within its weight_tolerance of the
  // recomputed ones, so its cost is matched more loosely then.
  const std::unique_ptr<Objective> objective = problem->MakeObjective(DerivativeMethod::kAutoDiff);
  objective->SetThreads(request.threads.value_or(0));
  double cost = kNaN;
  const bool ok = objective->Evaluate(problem->layout().FreeValues(theta), &cost, nullptr, nullptr);
  const double tolerance =
      (rebuilt.refrozen ? 1e-4 : 1e-9) * std::max(1.0, std::abs(expected_cost));
  if (!ok || !(std::abs(cost - expected_cost) <= tolerance)) {
    throw Error(request.result_path + ": the cost at the result's estimate on " + data_path +
                " is " + Fmt(cost, 12) + ", the result says " + Fmt(expected_cost, 12) +
                ": the log or the configuration (" + config_path +
                ") is not the one calibrated; give them with --data and --config");
  }
  const std::string html = BuildReportHtml(result, *problem, theta, problem->Diagnose(theta), *seq);
  WriteFileAtomically(request.output_path, html);
  if (log) {
    *log << "report written to " << request.output_path << " (" << html.size() / 1024 << " KiB)\n";
  }
}

}  // namespace pemcal
