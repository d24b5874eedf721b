#include <filesystem>

#include "apps/pemcal/commands.h"
#include "framework/atomic_file.h"
#include "framework/error.h"

namespace pemcal {

std::unique_ptr<ModelPlugin> ResultModel(const ConfigNode& result) {
  if (result.GetInt("pemcal_result", 0, 0, 1000) != 1) {
    result.AddError("pemcal_result", "expected a pemcal result file of schema version 1");
  }
  const std::string model_name = result.GetString("model", "");
  if (!Models().Has(model_name)) {
    result.AddError("model", Models().UnknownMessage(model_name));
  }
  if (!result.Section("parameters").IsDefined()) result.AddError("parameters", "missing");
  result.ThrowIfErrors();
  return Models().Create(model_name);
}

LoadOptions ResultDataFormat(const ConfigNode& result,
                             const std::optional<std::string>& config_arg,
                             bool with_columns) {
  LoadOptions load;
  if (!config_arg && result.Has("data_format")) {
    load = ParseDataOptions(result.Section("data_format"));
    result.ThrowIfErrors();
  } else {
    // A result written before data_format: the units are those of the
    // configuration it was calibrated with (reproduce.config, or --config).
    const ConfigNode reproduce = result.Section("reproduce");
    const std::string config_path = config_arg.value_or(reproduce.GetString("config", ""));
    std::error_code ec;
    if (config_path.empty() || !std::filesystem::is_regular_file(config_path, ec)) {
      throw Error(result.Where("data_format") +
                  ": missing (the result predates it), and the configuration it was calibrated "
                  "with" +
                  (config_path.empty() ? std::string() : " ('" + config_path + "')") +
                  " cannot be read, so the log's units are not known; give that configuration "
                  "with --config FILE, or calibrate again");
    }
    const ConfigNode cfg = ConfigNode::LoadFile(config_path);
    load = ParseDataOptions(cfg.Section("data"));
    cfg.ThrowIfErrors();
  }
  if (!with_columns) load.columns.clear();
  return load;
}

void ApplyCommand(const ApplyRequest& request) {
  const ConfigNode result = ConfigNode::LoadFile(request.result_path);
  const auto plugin = ResultModel(result);
  const ConfigNode parameters = result.Section("parameters");
  CheckWritable(request.output_path);
  CheckNotAnInput(
      request.output_path, "the calibrated log", {request.result_path, request.data_path});
  const LoadOptions load = ResultDataFormat(result, request.config_path, true);
  const Sequence log = LoadSequence(request.data_path, load);
  const Sequence calibrated = plugin->Apply(parameters, log);
  // The attitudes, before anything is written.
  const OrientationFrame frame = request.orientation_frame == "east_north_up"
                                     ? OrientationFrame::kEastNorthUp
                                     : OrientationFrame::kNorthWestUp;
  std::vector<std::pair<std::string, std::string>> attitude_files;
  if (!request.orientation_path.empty() || !request.smoothed_orientation_path.empty()) {
    // One rebuilt problem for both attitudes.
    const std::string& first = request.orientation_path.empty() ? request.smoothed_orientation_path
                                                                : request.orientation_path;
    RebuiltProblem rebuilt =
        RebuildProblem(result, request.config_path, request.data_path, first, "the orientation");
    // The tilt correction belongs to the calibration log's first rest: on
    // another log the attitude starts from that log's own rest.
    if (const ParameterBlock* tilt = rebuilt.problem->layout().Find("initial_tilt")) {
      rebuilt.theta.segment(tilt->offset, tilt->size()).setZero();
    }
    for (const auto& [path, estimate] :
         {std::pair{request.orientation_path, AttitudeEstimate::kFiltered},
          std::pair{request.smoothed_orientation_path, AttitudeEstimate::kSmoothed}}) {
      if (path.empty()) continue;
      CheckWritable(path);
      CheckNotAnInput(
          path,
          "the orientation",
          {request.result_path, request.data_path, rebuilt.config_path, request.output_path});
      std::vector<AttitudeSample> attitude;
      if (!rebuilt.problem->Attitude(rebuilt.theta, estimate, &attitude)) {
        throw Error(request.result_path + ": the model '" + result.GetString("model", "") +
                    "' gives no attitude on " + request.data_path);
      }
      attitude_files.emplace_back(path, OrientationCsv(attitude, frame));
    }
  }
  SaveSequence(calibrated, request.output_path);
  for (const auto& [path, text] : attitude_files) WriteFileAtomically(path, text);
}

std::string ListText() {
  std::string out = "models:\n";
  for (const auto& name : Models().Names()) {
    out += "  " + name + ": " + Models().Description(name) + "\n";
    for (const auto& block : Models().Create(name)->BlockNames()) out += "    - " + block + "\n";
  }
  out += "export formats:\n" + ExportFormatsText();
  out += "optimizers:\n";
  for (const auto& name : Optimizers().Names()) {
    out += "  " + name + ": " + Optimizers().Description(name) + "\n";
  }
  return out;
}

}  // namespace pemcal
