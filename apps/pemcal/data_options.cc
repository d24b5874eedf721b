#include <cmath>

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

LoadOptions ParseDataOptions(const ConfigNode& data) {
  LoadOptions o;
  data.Accept("path");
  const ConfigNode units = data.Section("units");
  // A log "in g" is in standard gravities (9.80665 m/s^2), as sensors report.
  const std::string acc = units.GetChoice("accelerometer", "m/s^2", {"m/s^2", "g"});
  o.units.acc_to_mps2 = acc == "g" ? 9.80665 : 1.0;
  o.units.acc_name = acc;
  const std::string gyro = units.GetChoice("gyroscope", "rad/s", {"rad/s", "deg/s"});
  o.units.gyro_to_radps = gyro == "deg/s" ? M_PI / 180.0 : 1.0;
  o.units.gyro_name = gyro;
  if (units.Has("time")) {
    const std::string t = units.GetChoice("time", "s", {"s", "ms", "us", "ns"});
    o.units.time_explicit = true;
    o.units.time_to_s = t == "ms" ? 1e-3 : t == "us" ? 1e-6 : t == "ns" ? 1e-9 : 1.0;
  }
  o.gap_factor = data.GetDouble("gap_factor", o.gap_factor, 1.5, 1e6);
  return o;
}

std::string ResolveConfigPath(const std::string& config_file, const std::string& path) {
  if (path.empty() || path[0] == '/') return path;
  const auto slash = config_file.find_last_of('/');
  if (slash == std::string::npos) return path;
  return config_file.substr(0, slash + 1) + path;
}

}  // namespace pemcal
