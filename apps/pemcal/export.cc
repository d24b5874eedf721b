// `pemcal export RESULT.yaml --format F --output FILE`: a result in the file
// format of another tool (the model plugin writes the text; README, "Use the
// result").
#include <ostream>
#include <string>
#include <vector>

#include "apps/pemcal/commands.h"
#include "framework/atomic_file.h"
#include "framework/error.h"
#include "models/imu/imu_export.h"

namespace pemcal {

namespace {

// The formats that name a ROS topic, "a and b".
std::string TopicFormats() {
  std::string out;
  for (const imu::FormatRequirements& r : imu::ImuFormatRequirements()) {
    if (r.has_rostopic) out += (out.empty() ? "" : " and ") + r.format;
  }
  return out;
}

// --rostopic: refused for a format without a topic or a name ROS refuses.
void CheckRosTopic(const ExportRequest& request, const imu::FormatRequirements* req) {
  if (!request.rostopic) return;
  if (!req || !req->has_rostopic) {
    throw Error("--rostopic: the format '" + request.format +
                "' names no ROS topic; --rostopic applies to " + TopicFormats() + " only");
  }
  const std::string problem = imu::RosTopicProblem(*request.rostopic);
  if (!problem.empty()) {
    throw Error("--rostopic: '" + *request.rostopic + "' " + problem +
                " (e.g. /imu0, /camera/imu)");
  }
}

// The warning for a written file that lacks keys its reader requires: the
// keys (with their units), then what to do, each distinct advice once.
void WarnOfMissingKeys(const std::string& path,
                       const imu::FormatRequirements& req,
                       const std::vector<imu::RequiredKey>& missing,
                       std::ostream* log) {
  if (!log || missing.empty()) return;
  std::string names, advice;
  for (const imu::RequiredKey& k : missing) {
    names += (names.empty() ? "" : ", ") + k.name + (k.unit.empty() ? "" : " (" + k.unit + ")");
    if (!k.how.empty() && advice.find(k.how) == std::string::npos) {
      advice += (advice.empty() ? "" : "; ") + k.how;
    }
  }
  const bool one = missing.size() == 1;
  *log << "warning: " << path << " lacks " << (one ? "a key" : "keys") << " that " << req.consumer
       << " requires: " << names << ".\n  The file is written, but its reader refuses it "
       << "until " << (one ? "that key is" : "they are") << " added. To do: "
       << (advice.empty() ? std::string("add ") + (one ? "it" : "them") + " to the file" : advice)
       << ".\n";
}

}  // namespace

void ExportCommand(const ExportRequest& request, std::ostream* log) {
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
  const imu::FormatRequirements* req = imu::FindFormatRequirements(request.format);
  CheckRosTopic(request, req);
  auto files = plugin->Export(result, request.format);
  if (request.rostopic) {
    for (auto& [suffix, text] : files) text = imu::WithRosTopic(text, *request.rostopic);
  }
  // Every file is checked before any is written: a failure leaves none.
  for (const auto& [suffix, text] : files) {
    CheckWritable(request.output_path + suffix);
    CheckNotAnInput(request.output_path + suffix, "the exported file", {request.result_path});
  }
  for (const auto& [suffix, text] : files) WriteFileAtomically(request.output_path + suffix, text);
  // Checked on the text written, so that a key the exporter learns to write
  // leaves the warning by itself.
  if (req) {
    for (const auto& [suffix, text] : files) {
      WarnOfMissingKeys(
          request.output_path + suffix, *req, imu::RequiredKeysMissing(text, req->keys), log);
    }
  }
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
