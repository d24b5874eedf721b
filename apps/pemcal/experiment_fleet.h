// The experiment kinds `fleet` (the logs of many sensors, one config, one
// result each) and `compare` (several optimizer backends over simulated
// runs or over a fleet's logs), and their PREFIX.md, computed from the
// parsed table as for montecarlo (docs/experiments.md).
#ifndef PEMCAL_APPS_PEMCAL_EXPERIMENT_FLEET_H_
#define PEMCAL_APPS_PEMCAL_EXPERIMENT_FLEET_H_

#include <string>
#include <vector>

#include "apps/pemcal/experiment.h"

namespace pemcal {

/// Text columns of the fleet and compare tables (every other field is a
/// number); in the CSV a field with a comma or a quote is quoted.
bool IsExperimentTextColumn(const std::string& column);

/// One log of a fleet.
struct FleetLog {
  std::string sensor;       ///< unique; names PREFIX/<sensor>.yaml
  std::string path;         ///< as listed, relative to the config's folder
  std::string file;         ///< the file to read
  std::string config_text;  ///< the config with this log's data and model overrides
};

/// The logs of experiment.logs (a glob string, or a list of paths or of
/// {sensor, path, data, model} maps) or experiment.manifest (a CSV file
/// with the header sensor,path); paths are relative to the config's
/// folder. Problems are recorded in `cfg` (reported by cfg.Finish()); a
/// log's overrides that do not make a valid data or model section throw
/// Error naming the entry.
std::vector<FleetLog> ParseFleetLogs(const ConfigNode& cfg, const std::string& config_path);

ExperimentTable RunFleet(const ExperimentContext& ctx);
ExperimentTable RunCompareExperiment(const ExperimentContext& ctx);

/// A table whose columns start with sensor,path (fleet) or log,sensor,backend (compare).
bool IsFleetTable(const ExperimentTable& table);
bool IsCompareTable(const ExperimentTable& table);
std::string FleetMarkdown(const ExperimentTable& table);
std::string CompareExperimentMarkdown(const ExperimentTable& table);

}  // namespace pemcal

#endif  // PEMCAL_APPS_PEMCAL_EXPERIMENT_FLEET_H_
