// The commands of the pemcal command line, as library functions so that the
// tests can run them without a process. Each throws pemcal::Error with a
// message naming the file, line or key on bad input, and writes its outputs
// only when it succeeds (atomically).
#ifndef PEMCAL_APPS_PEMCAL_COMMANDS_H_
#define PEMCAL_APPS_PEMCAL_COMMANDS_H_

#include <cstdint>
#include <iosfwd>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "framework/config.h"
#include "framework/model_plugin.h"
#include "framework/sequence.h"
#include "optimizers/optimizer.h"

namespace pemcal {

/// Every model and optimizer the command line knows.
const ModelRegistry& Models();
const OptimizerRegistry& Optimizers();

/// `data` section -> how to read a log. Keys: path, units {accelerometer:
/// m/s^2|g, gyroscope: rad/s|deg/s, time: s|ms|us|ns}, gap_factor.
LoadOptions ParseDataOptions(const ConfigNode& data);
/// A path from a config, relative to the config file's folder.
std::string ResolveConfigPath(const std::string& config_file, const std::string& path);

struct CalibrateRequest {
  std::string config_path;
  std::optional<std::string> data_path;    ///< overrides data.path
  std::optional<std::string> output_path;  ///< overrides output.path
};

struct CalibrationOutcome {
  Summary summary;
  std::unique_ptr<CalibrationProblem> problem;
  std::shared_ptr<const Sequence> log;
  Eigen::VectorXd theta;            ///< full parameter vector at the estimate
  Eigen::MatrixXd fisher;           ///< free x free, at the estimate
  Eigen::MatrixXd covariance;       ///< inverse Fisher (free x free)
  bool fisher_invertible = false;
  Diagnostics diagnostics;
  std::string model_name, output_path, result_yaml;
};

/// Runs a calibration; writes the result YAML (and calibrated CSV if
/// configured) when the estimate is usable. The iteration log goes to `log`.
CalibrationOutcome Calibrate(const CalibrateRequest& request, std::ostream* log);

struct SimulateRequest {
  std::string config_path;
  std::string output_path;
  std::optional<std::string> truth_path;
  std::optional<std::uint64_t> seed;
};
void SimulateCommand(const SimulateRequest& request, std::ostream* log);

struct ApplyRequest {
  std::string result_path, data_path, output_path;
};
void ApplyCommand(const ApplyRequest& request);

/// Text of `pemcal list`.
std::string ListText();

}  // namespace pemcal

#endif  // PEMCAL_APPS_PEMCAL_COMMANDS_H_
