#include <filesystem>
#include <ostream>

#include "apps/pemcal/commands.h"
#include "apps/pemcal/result_yaml.h"
#include "framework/atomic_file.h"
#include "framework/error.h"

namespace pemcal {

void SimulateCommand(const SimulateRequest& request, std::ostream* log) {
  const ConfigNode cfg = ConfigNode::LoadFile(request.config_path);
  const ConfigNode model = cfg.Section("model");
  const ConfigNode simulation = cfg.Section("simulation");
  const std::string model_name = model.GetString("name", "");
  const int config_seed = simulation.GetInt("seed", 1, 0, 2147483647);
  std::unique_ptr<Simulator> simulator;
  if (!Models().Has(model_name)) {
    model.AddError("name", Models().UnknownMessage(model_name));
  } else {
    simulator = Models().Create(model_name)->ParseSimulation(model, simulation);
  }
  // The calibration sections may sit in the same file; they are not used here.
  for (const char* key : {"data", "optimizer", "output"}) cfg.Accept(key);
  cfg.Finish();
  for (const std::string& path : {request.output_path, request.truth_path.value_or("")}) {
    if (path.empty()) continue;
    CheckWritable(path);  // the folder is created when the file is written
    CheckNotAnInput(path, "the simulated log", {request.config_path});
  }
  if (request.truth_path) {
    CheckNotAnInput(*request.truth_path, "the truth", {request.output_path});
  }
  const std::uint64_t seed = request.seed.value_or(static_cast<std::uint64_t>(config_seed));
  std::vector<NamedValue> truth;
  const Sequence seq = simulator->Run(seed, &truth);
  if (request.truth_path) {
    YamlTree tree;
    tree.Set("pemcal_truth", 1.0);
    tree.Set("model", model_name);
    tree.Set("seed", static_cast<double>(seed));
    tree.Set("samples", static_cast<double>(seq.size()));
    tree.SetAll("parameters", truth);
    WriteFileAtomically(*request.truth_path,
                        tree.Emit("true parameters of a simulated log (pemcal simulate)"));
  }
  SaveSequence(seq, request.output_path);
  if (log) {
    *log << "simulated " << seq.size() << " samples (" << seq.t.back() - seq.t.front()
         << " s, seed " << seed << ") to " << request.output_path << "\n";
  }
}

}  // namespace pemcal
