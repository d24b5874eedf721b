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

void ApplyCommand(const ApplyRequest& request) {
  const ConfigNode result = ConfigNode::LoadFile(request.result_path);
  const auto plugin = ResultModel(result);
  const ConfigNode parameters = result.Section("parameters");
  CheckWritable(request.output_path);
  CheckNotAnInput(request.output_path, "the calibrated log",
                  {request.result_path, request.data_path});
  LoadOptions load;  // the log is read in SI units, as `calibrate` reads it by default
  const Sequence log = LoadSequence(request.data_path, load);
  const Sequence calibrated = plugin->Apply(parameters, log);
  SaveSequence(calibrated, request.output_path);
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
