// `pemcal export RESULT.yaml --format F --output FILE`: a result in the file
// format of another tool (the model plugin writes the text; README, "Use the
// result").
#include <string>

#include "apps/pemcal/commands.h"
#include "framework/atomic_file.h"
#include "framework/error.h"

namespace pemcal {

void ExportCommand(const ExportRequest& request) {
  const ConfigNode result = ConfigNode::LoadFile(request.result_path);
  const auto plugin = ResultModel(result);
  const std::string model_name = result.GetString("model", "");
  std::string known;
  bool found = false;
  for (const auto& [name, description] : plugin->ExportFormats()) {
    known += (known.empty() ? "" : ", ") + name;
    found = found || name == request.format;
  }
  if (!found) {
    throw Error("--format: unknown format '" + request.format + "' for a result of model '" +
                model_name + "'; expected one of: " + (known.empty() ? "(none)" : known));
  }
  const auto files = plugin->Export(result, request.format);
  // Every file is checked before any is written: a failure leaves none.
  for (const auto& [suffix, text] : files) {
    CheckWritable(request.output_path + suffix);
    CheckNotAnInput(request.output_path + suffix, "the exported file", {request.result_path});
  }
  for (const auto& [suffix, text] : files) WriteFileAtomically(request.output_path + suffix, text);
}

std::string ExportFormatsText() {
  std::string out;
  for (const auto& model : Models().Names()) {
    for (const auto& [name, description] : Models().Create(model)->ExportFormats()) {
      out += "  " + name + " (" + model + "): " + description + "\n";
    }
  }
  return out;
}

}  // namespace pemcal
