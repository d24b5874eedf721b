// The logs of a fleet (experiment_fleet.h): experiment.logs as a glob
// string or a list, or experiment.manifest, each log with the config's
// `data` and `model` sections and its own overrides merged into them.
//
// YAML (section `experiment`), one of:
//   logs: "../data/mikoff_mpu9150/imu*.csv"        # a glob, sorted; sensor = file stem
//   logs:                                          # a list of paths or maps
//     - ../data/mikoff_mpu9150/imu0.csv
//     - {sensor: xsens, path: ../data/imu_tk_xsens/xsens.csv, model: {gravity: 9.81744}}
//   manifest: fleet.csv                            # CSV: header sensor,path
#include <glob.h>

#include <fstream>
#include <map>
#include <sstream>

#include "apps/pemcal/commands.h"
#include "apps/pemcal/experiment_fleet.h"
#include "framework/error.h"

namespace pemcal {

namespace {

struct Listed {
  std::string sensor, path, where;
  YAML::Node data, model;  // overrides; undefined: none
};

std::string Stem(const std::string& path) {
  const auto slash = path.find_last_of('/');
  std::string name = slash == std::string::npos ? path : path.substr(slash + 1);
  const auto dot = name.find_last_of('.');
  return dot == std::string::npos || dot == 0 ? name : name.substr(0, dot);
}

bool ValidSensor(const std::string& name) {
  if (name.empty() || name[0] == '.') return false;
  for (char c : name) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '-' && c != '.')
      return false;
  }
  return true;
}

// `over` laid onto `base`: maps key by key (recursively), anything else replaced.
YAML::Node Merged(const YAML::Node& base, const YAML::Node& over) {
  if (!over.IsDefined() || over.IsNull()) return YAML::Clone(base);
  if (!base.IsDefined() || !base.IsMap() || !over.IsMap()) return YAML::Clone(over);
  YAML::Node out = YAML::Clone(base);
  for (const auto& kv : over) {
    const std::string key = kv.first.as<std::string>();
    out[key] = Merged(base[key], kv.second);
  }
  return out;
}

std::vector<Listed> FromGlob(const ConfigNode& experiment,
                             const std::string& pattern,
                             const std::string& config_path) {
  const std::string resolved = ResolveConfigPath(config_path, pattern);
  const std::string folder = ResolveConfigPath(config_path, "x");
  const std::string prefix = folder.substr(0, folder.size() - 1);  // "" or ".../"
  std::vector<Listed> out;
  glob_t g{};
  const int rc = glob(resolved.c_str(), 0, nullptr, &g);
  for (std::size_t i = 0; rc == 0 && i < g.gl_pathc; ++i) {
    std::string match = g.gl_pathv[i];
    if (!prefix.empty() && pattern[0] != '/' && match.compare(0, prefix.size(), prefix) == 0) {
      match = match.substr(prefix.size());
    }
    out.push_back({Stem(match), match, experiment.Where("logs"), {}, {}});
  }
  globfree(&g);
  if (out.empty()) {
    experiment.AddError("logs", "'" + pattern + "' matches no file (as " + resolved + ")");
  }
  return out;
}

std::vector<Listed> FromList(const ConfigNode& experiment) {
  std::vector<Listed> out;
  const YAML::Node raw = experiment.Raw("logs");
  const std::vector<ConfigNode> list = experiment.List("logs");
  for (std::size_t i = 0; i < list.size(); ++i) {
    const ConfigNode& e = list[i];
    if (raw[i].IsScalar()) {
      const std::string path = raw[i].as<std::string>();
      out.push_back(
          {Stem(path), path, experiment.Where("logs") + " entry " + std::to_string(i + 1), {}, {}});
      continue;
    }
    if (!raw[i].IsMap() || !e.Has("path")) {
      e.AddError("", "expected a path or {sensor: NAME, path: LOG, data: {...}, model: {...}}");
      continue;
    }
    const std::string path = e.GetString("path", "");
    Listed l{e.GetString("sensor", Stem(path)), path, e.Where(""), e.Raw("data"), e.Raw("model")};
    for (const char* key : {"data", "model"}) {
      const YAML::Node n = raw[i][key];
      if (n.IsDefined() && !n.IsNull() && !n.IsMap())
        e.AddError(key, "expected a map of overrides");
    }
    out.push_back(std::move(l));
  }
  if (list.empty()) experiment.AddError("logs", "empty; expected a glob string or a list of logs");
  return out;
}

std::vector<Listed> FromManifest(const ConfigNode& experiment, const std::string& config_path) {
  const std::string manifest = ResolveConfigPath(config_path, experiment.GetString("manifest", ""));
  std::ifstream in(manifest, std::ios::binary);
  if (!in) throw Error(experiment.Where("manifest") + ": " + manifest + " cannot be read");
  std::vector<Listed> out;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::string where = manifest + ":" + std::to_string(n);
    if (n == 1) {
      if (line != "sensor,path") throw Error(where + ": the header must be sensor,path");
      continue;
    }
    if (line.empty()) continue;
    const auto comma = line.find(',');
    if (comma == std::string::npos || comma == 0 || comma + 1 == line.size()) {
      throw Error(where + ": expected SENSOR,PATH");
    }
    out.push_back({line.substr(0, comma), line.substr(comma + 1), where, {}, {}});
  }
  if (out.empty()) throw Error(manifest + ": lists no log");
  return out;
}

// The config text of one log; throws Error naming the entry when its
// overrides do not make valid data and model sections.
std::string LogConfigText(const YAML::Node& root, const Listed& l, const std::string& config_path) {
  YAML::Node merged = YAML::Clone(root);
  merged["data"] = Merged(root["data"], l.data);
  merged["model"] = Merged(root["model"], l.model);
  YAML::Emitter emitter;
  emitter << merged;
  const std::string text = std::string(emitter.c_str()) + "\n";
  if (!l.data.IsDefined() && !l.model.IsDefined()) return text;
  try {
    const ConfigNode m = ConfigNode::LoadString(text, config_path);
    ParseDataOptions(m.Section("data"));
    m.Section("data").Accept("path");
    ParseModelSection(m.Section("model"));
    for (const auto& kv : merged) m.Accept(kv.first.as<std::string>());
    m.Finish();
  } catch (const Error& e) {
    throw Error(l.where + ": with this log's overrides: " + e.what());
  }
  return text;
}

}  // namespace

std::vector<FleetLog> ParseFleetLogs(const ConfigNode& cfg, const std::string& config_path) {
  const ConfigNode experiment = cfg.Section("experiment");
  std::vector<Listed> listed;
  if (experiment.Has("logs") == experiment.Has("manifest")) {
    experiment.AddError("logs",
                        "give the fleet's logs either here (a glob or a list) or as "
                        "experiment.manifest (a CSV file sensor,path), one of the two");
    experiment.Accept("manifest");
    return {};
  }
  if (experiment.Has("manifest")) {
    listed = FromManifest(experiment, config_path);
  } else if (experiment.Raw("logs").IsScalar()) {
    listed = FromGlob(experiment, experiment.GetString("logs", ""), config_path);
  } else {
    listed = FromList(experiment);
  }
  const YAML::Node root = YAML::LoadFile(config_path);
  std::vector<FleetLog> logs;
  std::map<std::string, std::string> where_of;
  for (const Listed& l : listed) {
    if (!ValidSensor(l.sensor)) {
      throw Error(l.where + ": sensor '" + l.sensor +
                  "' is not a file name (letters, digits, "
                  "_ - . only); give the entry a `sensor` name");
    }
    const auto [it, inserted] = where_of.emplace(l.sensor, l.where);
    if (!inserted) {
      throw Error(l.where + ": sensor '" + l.sensor + "' is also " + it->second +
                  "; give each log its own `sensor` name");
    }
    logs.push_back({l.sensor,
                    l.path,
                    ResolveConfigPath(config_path, l.path),
                    LogConfigText(root, l, config_path)});
  }
  return logs;
}

bool IsExperimentTextColumn(const std::string& column) {
  return column == "sensor" || column == "path" || column == "message" || column == "backend";
}

}  // namespace pemcal
