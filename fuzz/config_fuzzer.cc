// libFuzzer target for the YAML configuration reader (framework/config.h)
// and the parsing of every section by the command line and the accgyro
// model. The input is the text of a YAML file; it is read three times, the
// way the commands read their files up to their checks, and no command runs:
//   1. as `pemcal calibrate` reads a config (apps/pemcal/calibrate.cc, up to
//      cfg.Finish()): data, model (the plugin's ParseCalibration), optimizer
//      (the backend's options), output; once accepted, the model's problem
//      set-up (CreateCalibrationProblem: rest detection, nuisance estimates,
//      parameter layout) on a fixed three-second simulated log;
//   2. as `pemcal simulate` reads one (apps/pemcal/simulate.cc): model and
//      simulation (the plugin's ParseSimulation);
//   3. as `pemcal apply` reads a result file (apps/pemcal/apply.cc): the
//      plugin's Apply on a two-sample log;
//   4. as `pemcal export` reads one: every export format of its model, to
//      text.
// No file is read or written, no optimizer runs, and the only simulation is
// the set-up log, made once.
//
// Expected outcome: a pemcal::Error (syntax errors included: the reader
// converts yaml-cpp's exceptions). Findings: any other exception, a crash, a
// sanitizer report, or a configuration that passes Finish() without the
// objects that the commands then use. PEMCAL_FUZZ_VERBOSE=1 prints the
// expected errors (to see how far a seed gets).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <optional>
#include <string>
#include <typeinfo>

#include "apps/pemcal/commands.h"
#include "framework/config.h"
#include "framework/error.h"
#include "models/accgyro/accgyro_simulator.h"

namespace {

using pemcal::ConfigNode;

// A config in the working folder: relative paths stay relative.
const char* const kSource = "fuzz_config.yaml";

[[noreturn]] void Finding(const std::string& what) {
  std::fprintf(stderr, "config_fuzzer: %s\n", what.c_str());
  std::fflush(stderr);
  std::abort();
}

// The log of the problem set-up: 1 s rest, a 90 deg turn about x in 1 s, 1 s
// rest, at 50 Hz, noise-free (the same for every input).
std::shared_ptr<const pemcal::Sequence> SetUpLog() {
  static const std::shared_ptr<const pemcal::Sequence> log = [] {
    pemcal::accgyro::SimulationOptions o;
    o.sample_rate_hz = 50.0;
    o.profile = {{1.0, -1, 0.0}, {1.0, 0, M_PI / 2}, {1.0, -1, 0.0}};
    o.acc_sigma = 0.0;
    o.gyro_sigma = 0.0;
    pemcal::accgyro::SimulatedTruth truth;
    auto seq = std::make_shared<pemcal::Sequence>(pemcal::accgyro::Simulate(o, 1, &truth));
    seq->source = "fuzz_log.csv";
    return seq;
  }();
  return log;
}

void ReadAsCalibrate(const std::string& text) {
  const ConfigNode cfg = ConfigNode::LoadString(text, kSource);
  const ConfigNode data = cfg.Section("data");
  const pemcal::LoadOptions load = pemcal::ParseDataOptions(data);
  pemcal::ParseDataPath(data, kSource, std::nullopt);
  const pemcal::ModelChoice model = pemcal::ParseModelSection(cfg.Section("model"));
  const pemcal::OptimizerChoice opt = pemcal::ParseOptimizerSection(cfg.Section("optimizer"));
  const ConfigNode output = cfg.Section("output");
  output.Accept("path");
  if (!output.Has("path")) output.AddError("path", "missing");
  pemcal::ResolveConfigPath(kSource, output.GetString("path", ""));
  if (output.Has("calibrated_csv")) {
    pemcal::ResolveConfigPath(kSource, output.GetString("calibrated_csv", ""));
  }
  cfg.Accept("simulation");
  cfg.Finish();
  // Accepted: Calibrate() would now use all of these.
  if (!model.plugin || !model.config) Finding("Finish() accepted a config without a model");
  if (!opt.optimizer) Finding("Finish() accepted a config without an optimizer");
  if (!(load.gap_factor >= 1.5) || !std::isfinite(load.units.time_to_s) ||
      !(load.units.acc_to_mps2 > 0.0) || !(load.units.gyro_to_radps > 0.0)) {
    Finding("Finish() accepted data options out of their range");
  }
  const auto problem = pemcal::CreateCalibrationProblem(model, SetUpLog(), cfg);
  if (!problem) Finding("CreateCalibrationProblem returned no problem");
  if (!problem->layout().FreeValues().allFinite()) {
    Finding("the initial free parameters are not finite");
  }
}

void ReadAsSimulate(const std::string& text) {
  const ConfigNode cfg = ConfigNode::LoadString(text, kSource);
  const ConfigNode model = cfg.Section("model");
  const ConfigNode simulation = cfg.Section("simulation");
  const std::string name = model.GetString("name", "");
  simulation.GetInt("seed", 1, 0, 2147483647);
  std::unique_ptr<pemcal::Simulator> simulator;
  if (!pemcal::Models().Has(name)) {
    model.AddError("name", pemcal::Models().UnknownMessage(name));
  } else {
    simulator = pemcal::Models().Create(name)->ParseSimulation(model, simulation);
  }
  for (const char* key : {"data", "optimizer", "output"}) cfg.Accept(key);
  cfg.Finish();
  if (!simulator) Finding("Finish() accepted a simulation config without a simulator");
}

void ReadAsResult(const std::string& text) {
  const ConfigNode result = ConfigNode::LoadString(text, kSource);
  const auto plugin = pemcal::ResultModel(result);
  pemcal::Sequence log;
  log.source = "fuzz_log.csv";
  log.t = {0.0, 0.01};
  log.acc = {Eigen::Vector3d(0.1, 0.2, 9.8), Eigen::Vector3d(0.1, 0.2, 9.8)};
  log.gyro = {Eigen::Vector3d(0.01, 0.02, 0.03), Eigen::Vector3d(0.01, 0.02, 0.03)};
  log.SplitParts(5.0);
  const pemcal::Sequence out = plugin->Apply(result.Section("parameters"), log);
  if (out.size() != log.size()) Finding("Apply changed the number of samples");
}

// 4. as `pemcal export` reads a result (apps/pemcal/export.cc): every format
// of the model, to text only.
void ReadAsExport(const std::string& text) {
  const ConfigNode result = ConfigNode::LoadString(text, kSource);
  const auto plugin = pemcal::ResultModel(result);
  for (const auto& [format, description] : plugin->ExportFormats()) {
    for (const auto& [suffix, file] : plugin->Export(result, format)) {
      if (file.empty()) Finding("export " + format + " gave an empty file");
    }
  }
}

template <class F>
void Expecting(const char* pass, F read, const std::string& text) {
  try {
    read(text);
  } catch (const pemcal::Error& e) {
    if (std::string(e.what()).empty()) Finding(std::string(pass) + ": an Error without a message");
    if (std::getenv("PEMCAL_FUZZ_VERBOSE")) std::fprintf(stderr, "%s: %s\n", pass, e.what());
  } catch (const std::exception& e) {
    Finding(std::string(pass) + ": unexpected exception " + typeid(e).name() + ": " + e.what());
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  Expecting("calibrate", ReadAsCalibrate, text);
  Expecting("simulate", ReadAsSimulate, text);
  Expecting("result", ReadAsResult, text);
  Expecting("export", ReadAsExport, text);
  return 0;
}
