// `pemcal check` (check.h): the new log fitted as the old result was, then
// compared with it (check_compare.cc).
#include "apps/pemcal/check.h"

#include <cmath>
#include <filesystem>
#include <memory>
#include <ostream>

#include "apps/pemcal/commands.h"
#include "apps/pemcal/result_nodes.h"
#include "framework/atomic_file.h"
#include "framework/error.h"
#include "optimizers/frozen_weights.h"

namespace pemcal {
namespace {

using result_nodes::Numbers;

// What the check needs of the old result, every missing key named at once.
struct OldResult {
  std::string config_path;
  std::vector<std::string> free_blocks, free_entries;
  std::vector<double> theta, fisher;
};

OldResult ReadOldResult(const ConfigNode& result, const std::optional<std::string>& config_arg) {
  ResultModel(result);  // pemcal_result, model, parameters
  const ConfigNode reproduce = result.Section("reproduce");
  if (!reproduce.IsDefined()) {
    throw Error(result.Where("reproduce") +
                ": missing (the result predates it), so the configuration and the free blocks "
                "it was calibrated with are not known; calibrate again");
  }
  OldResult old;
  old.config_path = config_arg.value_or(reproduce.GetString("config", ""));
  old.free_blocks = reproduce.GetStringList("free_blocks");
  if (!reproduce.Has("free_blocks")) reproduce.AddError("free_blocks", "missing");
  if (!reproduce.Has("theta")) reproduce.AddError("theta", "missing");
  const ConfigNode uncertainty = result.Section("uncertainty");
  for (const char* key : {"free_parameters", "fisher_information"}) {
    if (!uncertainty.Has(key)) {
      uncertainty.AddError(key, "missing; the check needs the old estimate's Fisher information");
    }
  }
  old.free_entries = uncertainty.GetStringList("free_parameters");
  result.ThrowIfErrors();
  if (!result.Section("identifiability").GetBool("identifiable", false)) {
    throw Error(result.Section("identifiability").Where("identifiable") +
                ": not true: the old estimate has no standard errors (not converged or not "
                "identifiable), so there is nothing to test it with; calibrate again");
  }
  old.theta = Numbers(reproduce.Raw("theta"), reproduce.Where("theta"));
  old.fisher =
      Numbers(uncertainty.Raw("fisher_information"), uncertainty.Where("fisher_information"));
  const std::size_t n = old.free_entries.size();
  if (old.fisher.size() != n * n) {
    throw Error(uncertainty.Where("fisher_information") + ": " + std::to_string(old.fisher.size()) +
                " numbers; expected " + std::to_string(n) + " x " + std::to_string(n) +
                " (uncertainty.free_parameters)");
  }
  std::error_code ec;
  if (old.config_path.empty() || !std::filesystem::is_regular_file(old.config_path, ec)) {
    throw Error((config_arg ? std::string("--config") : reproduce.Where("config")) + ": '" +
                old.config_path +
                "' not found; give the configuration the result was calibrated with by --config "
                "FILE");
  }
  return old;
}

struct NewFit {
  std::unique_ptr<CalibrationProblem> problem;
  Eigen::VectorXd x_old, x_new;
  Eigen::MatrixXd fisher_old, fisher_new;
};

// The new log's problem: the old configuration with the old free blocks,
// the log read as the old calibration read its log.
std::unique_ptr<CalibrationProblem> NewProblem(const ConfigNode& result,
                                               const OldResult& old,
                                               const CheckRequest& request,
                                               OptimizerChoice* opt) {
  const ConfigNode cfg = ConfigNode::LoadFile(old.config_path);
  const ModelChoice model = ParseModelSection(cfg.Section("model"));
  *opt = ParseOptimizerSection(cfg.Section("optimizer"));
  // The log is read by the result's data_format (ResultDataFormat below).
  for (const char* key : {"data", "output", "simulation", "compare"}) cfg.Accept(key);
  cfg.Finish();
  if (model.name != result.GetString("model", "")) {
    throw Error(cfg.Section("model").Where("name") + ": model '" + model.name +
                "', but the result " + request.result_path + " is of model '" +
                result.GetString("model", "") + "'");
  }
  const LoadOptions load = ResultDataFormat(result, request.config_path, true);
  auto log = std::make_shared<const Sequence>(LoadSequence(request.data_path, load));
  const std::unique_ptr<ModelConfig> with_free =
      model.plugin->WithFreeBlocks(*model.config, old.free_blocks, nullptr, nullptr);
  if (!with_free) {
    throw Error(result.Section("reproduce").Where("free_blocks") + ": the model '" + model.name +
                "' cannot set its free blocks");
  }
  return CreateCalibrationProblem(*model.plugin, *with_free, log, cfg);
}

NewFit FitNewLog(const ConfigNode& result, const OldResult& old, const CheckRequest& request) {
  OptimizerChoice opt;
  NewFit fit;
  fit.problem = NewProblem(result, old, request, &opt);
  CalibrationProblem& problem = *fit.problem;
  const ParameterLayout& layout = problem.layout();
  const ConfigNode reproduce = result.Section("reproduce");
  if (static_cast<int>(old.theta.size()) != layout.size()) {
    throw Error(reproduce.Where("theta") + ": " + std::to_string(old.theta.size()) +
                " values; the model of " + old.config_path + " has " +
                std::to_string(layout.size()) + " parameters");
  }
  if (layout.FreeEntryNames() != old.free_entries) {
    throw Error(result.Section("uncertainty").Where("free_parameters") +
                ": not the free entries of " + old.config_path +
                " with the blocks of "
                "reproduce.free_blocks; give the configuration it was calibrated with by --config");
  }
  const int n = layout.num_free();
  fit.x_old =
      layout.FreeValues(Eigen::Map<const Eigen::VectorXd>(old.theta.data(), old.theta.size()));
  fit.fisher_old =
      Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
          old.fisher.data(), n, n);
  // From the configuration's start, as a calibration of the new log would
  // begin: the new estimate owes nothing to the old one.
  const std::unique_ptr<Objective> objective = problem.MakeObjective(opt.derivatives);
  objective->SetThreads(EffectiveThreads(request.threads, opt.threads));
  fit.x_new = layout.FreeValues();
  opt.optimizer->set_log(nullptr);
  const Summary s =
      MinimizeWithFrozenWeights(problem, *opt.optimizer, *objective, &fit.x_new, nullptr).summary;
  if (!s.IsConverged()) {
    throw Error(request.data_path + ": the fit of the new log did not converge (" +
                ToString(s.termination) + ": " + s.message +
                "); its estimate has no standard errors to test with. Calibrate it with `pemcal "
                "calibrate " +
                old.config_path + " --data " + request.data_path + "` to see why");
  }
  std::unique_ptr<Objective> exact;
  if (opt.derivatives != DerivativeMethod::kAutoDiff) {
    exact = problem.MakeObjective(DerivativeMethod::kAutoDiff);
  }
  double cost = 0.0;
  Eigen::VectorXd g;
  if (!(exact ? *exact : *objective).Evaluate(fit.x_new, &cost, &g, &fit.fisher_new)) {
    throw Error(request.data_path +
                ": the Fisher information cannot be evaluated at the new "
                "estimate");
  }
  const IdentifiabilityReport id = AnalyzeIdentifiability(fit.fisher_new, layout.FreeEntryNames());
  if (!id.identifiable) {
    throw Error(request.data_path +
                ": the free blocks of the old result are not identifiable "
                "from the new log (smallest scaled eigenvalue " +
                result_nodes::Fmt(id.eigenvalues.size() ? id.eigenvalues[0] : 0.0, 3) +
                "); record it with the protocol of the old calibration");
  }
  return fit;
}

}  // namespace

CheckOutcome CheckCommand(const CheckRequest& request, std::ostream* log) {
  if (!(request.level > 0.0 && request.level < 1.0)) {
    throw Error("--level: " + result_nodes::Fmt(request.level) + "; expected 0 < level < 1");
  }
  const ConfigNode result = ConfigNode::LoadFile(request.result_path);
  const OldResult old = ReadOldResult(result, request.config_path);
  if (request.output_path) {
    CheckWritable(*request.output_path);
    CheckNotAnInput(*request.output_path,
                    "the check",
                    {request.result_path, request.data_path, old.config_path});
  }
  const NewFit fit = FitNewLog(result, old, request);
  CheckOutcome out = CompareEstimates(fit.problem->layout(),
                                      fit.x_old,
                                      fit.fisher_old,
                                      fit.x_new,
                                      fit.fisher_new,
                                      request.level,
                                      request.include_gyroscope_bias);
  out.x_old = fit.x_old;
  out.x_new = fit.x_new;
  out.fisher_old = fit.fisher_old;
  out.fisher_new = fit.fisher_new;
  out.yaml = CheckYaml(out, request.result_path, request.data_path);
  if (request.output_path) {
    EnsureParentFolder(*request.output_path);
    WriteFileAtomically(*request.output_path, out.yaml);
  }
  if (log) {
    *log << CheckText(out, request.result_path, request.data_path);
    if (request.output_path) *log << "check written to " << *request.output_path << "\n";
  }
  return out;
}

}  // namespace pemcal
