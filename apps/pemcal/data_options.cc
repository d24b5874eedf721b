#include <cmath>
#include <cstdlib>
#include <map>

#include "apps/pemcal/commands.h"
#include "models/register_models.h"
#include "optimizers/register_optimizers.h"

namespace pemcal {

const ModelRegistry& Models() {
  static const ModelRegistry* registry = [] {
    auto* r = new ModelRegistry("model");
    RegisterBuiltinModels(r);
    return r;
  }();
  return *registry;
}

const OptimizerRegistry& Optimizers() {
  static const OptimizerRegistry* registry = [] {
    auto* r = new OptimizerRegistry("optimizer");
    RegisterBuiltinOptimizers(r);
    return r;
  }();
  return *registry;
}

namespace {

// A unit of `units.key`: one of the named ones (each with its factor to SI),
// or a positive number, the factor to SI of one unit of the file (raw
// counts: 9.80665 / 16384 for an accelerometer at +-2 g). Sets *name to the
// text as configured (the result's data_format repeats it).
double UnitFactor(const ConfigNode& units,
                  const std::string& key,
                  const std::string& fallback,
                  const std::vector<std::pair<std::string, double>>& named,
                  const std::string& si_name,
                  std::string* name) {
  *name = units.GetString(key, fallback);
  for (const auto& [unit, factor] : named) {
    if (unit == *name) return factor;
  }
  char* end = nullptr;
  const double v = std::strtod(name->c_str(), &end);
  if (!name->empty() && end == name->c_str() + name->size() && std::isfinite(v) && v > 0.0) {
    return v;
  }
  std::string list;
  for (const auto& [unit, factor] : named) list += unit + ", ";
  units.AddError(key,
                 "unknown unit '" + *name + "'; expected " + list +
                     "or a positive number (the factor to " + si_name +
                     " of one unit of the file, e.g. for raw counts)");
  *name = fallback;
  return named.front().second;
}

}  // namespace

const std::vector<std::string>& LogColumnNames() {
  static const std::vector<std::string> names = {
      "t", "ax", "ay", "az", "gx", "gy", "gz", "mx", "my", "mz"};
  return names;
}

LoadOptions ParseDataOptions(const ConfigNode& data) {
  LoadOptions o;
  data.Accept("path");
  const ConfigNode units = data.Section("units");
  // A log "in g" is in standard gravities (9.80665 m/s^2), as sensors report.
  o.units.acc_to_mps2 = UnitFactor(units,
                                   "accelerometer",
                                   "m/s^2",
                                   {{"m/s^2", 1.0}, {"g", 9.80665}},
                                   "m/s^2",
                                   &o.units.acc_name);
  o.units.gyro_to_radps = UnitFactor(units,
                                     "gyroscope",
                                     "rad/s",
                                     {{"rad/s", 1.0}, {"deg/s", M_PI / 180.0}},
                                     "rad/s",
                                     &o.units.gyro_name);
  if (units.Has("time")) {
    const std::string t = units.GetChoice("time", "s", {"s", "ms", "us", "ns"});
    o.units.time_explicit = true;
    o.units.time_name = t;
    o.units.time_to_s = t == "ms" ? 1e-3 : t == "us" ? 1e-6 : t == "ns" ? 1e-9 : 1.0;
  }
  // data.columns: pemcal's name -> the header's (each of the ten names at
  // most once; Finish() reports any other key with the list of these).
  if (data.Has("columns")) {
    const ConfigNode columns = data.Section("columns");
    std::map<std::string, std::string> first_name;  // header name -> pemcal name
    for (const std::string& name : LogColumnNames()) {
      if (!columns.Has(name)) continue;
      const std::string header = columns.GetString(name, "");
      if (header.empty()) {
        columns.AddError(name, "expected the name of a column of the log's header");
        continue;
      }
      const auto [it, inserted] = first_name.emplace(header, name);
      if (!inserted) {
        columns.AddError(name,
                         "the header column '" + header + "' is already mapped to " + it->second +
                             "; each column can be read once");
        continue;
      }
      o.columns[name] = header;
    }
  }
  o.gap_factor = data.GetDouble("gap_factor", o.gap_factor, 1.5, 1e6);
  return o;
}

std::vector<std::pair<std::string, std::string>> DataFormatEntries(const LoadOptions& load) {
  std::vector<std::pair<std::string, std::string>> out = {
      {"units.accelerometer", load.units.acc_name}, {"units.gyroscope", load.units.gyro_name}};
  if (load.units.time_explicit) out.push_back({"units.time", load.units.time_name});
  for (const std::string& name : LogColumnNames()) {
    const auto it = load.columns.find(name);
    if (it != load.columns.end()) out.push_back({"columns." + name, it->second});
  }
  return out;
}

std::string ResolveConfigPath(const std::string& config_file, const std::string& path) {
  if (path.empty() || path[0] == '/') return path;
  const auto slash = config_file.find_last_of('/');
  if (slash == std::string::npos) return path;
  return config_file.substr(0, slash + 1) + path;
}

}  // namespace pemcal
