// The commands of the pemcal command line, as library functions so that the
// tests can run them without a process. Each throws pemcal::Error with a
// message naming the file, line or key on bad input, and writes its outputs
// only when it succeeds (atomically).
#ifndef PEMCAL_APPS_PEMCAL_COMMANDS_H_
#define PEMCAL_APPS_PEMCAL_COMMANDS_H_

#include <Eigen/Core>
#include <cstdint>
#include <iosfwd>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "apps/pemcal/exit_status.h"
#include "framework/config.h"
#include "framework/identifiability.h"
#include "framework/model_fit.h"
#include "framework/model_plugin.h"
#include "framework/sequence.h"
#include "optimizers/model_selection.h"
#include "optimizers/optimizer.h"

namespace pemcal {

/// Every model and optimizer the command line knows.
const ModelRegistry& Models();
const OptimizerRegistry& Optimizers();

/// `data` section -> how to read a log. Keys: path, units {accelerometer:
/// m/s^2|g|factor, gyroscope: rad/s|deg/s|factor, time: s|ms|us|ns},
/// columns {t|ax|...|mz: the header's name}, gap_factor. A result's
/// `data_format` section has the same keys (but path and gap_factor).
LoadOptions ParseDataOptions(const ConfigNode& data);
/// pemcal's log column names: t, ax, ay, az, gx, gy, gz, mx, my, mz.
const std::vector<std::string>& LogColumnNames();
/// The (dotted key, text) pairs of a result's `data_format` section: the
/// units and columns as configured, so that `apply` reads another log of
/// the sensor as the calibration read its log.
std::vector<std::pair<std::string, std::string>> DataFormatEntries(const LoadOptions& load);
/// A path from a config, relative to the config file's folder.
std::string ResolveConfigPath(const std::string& config_file, const std::string& path);

struct CalibrateRequest {
  std::string config_path;
  std::optional<std::string> data_path;    ///< overrides data.path
  std::optional<std::string> output_path;  ///< overrides output.path
  std::optional<int> threads;              ///< overrides optimizer.threads
  /// Overrides output.report (the HTML report); empty: no report.
  std::optional<std::string> report_path;
  /// The configuration's YAML (or JSON) text instead of a file: config_path
  /// then only names it in messages ("config"), and its relative paths are
  /// relative to the working folder.
  std::optional<std::string> config_text = std::nullopt;
  /// false: output.path may be left out, and the result is then only
  /// returned (CalibrationOutcome::result_yaml), not written.
  bool require_output_path = true;
  /// The log's header is pemcal's own (t, ax, ...: Python's arrays written
  /// as CSV): data.columns is not applied to it; data.units still is.
  bool log_has_pemcal_columns = false;
  /// A log already in memory (e.g. simulated by `pemcal experiment`): the
  /// data section's path is then neither required nor read.
  std::shared_ptr<const Sequence> log = nullptr;
  /// false: no file is written (output.* and report_path are ignored); the
  /// outcome is only returned.
  bool write_files = true;
  /// --accept-poor-fit: a poor fit is accepted (as output.accept_poor_fit:
  /// true), so the exit status is not 7 (apps/pemcal/exit_status.h).
  bool accept_poor_fit = false;
};

struct CalibrationOutcome {
  Summary summary;
  std::unique_ptr<CalibrationProblem> problem;
  std::shared_ptr<const Sequence> log;
  Eigen::VectorXd theta;           ///< full parameter vector at the estimate
  Eigen::MatrixXd fisher;          ///< free x free, at the estimate
  Eigen::MatrixXd covariance;      ///< inverse Fisher (free x free)
  bool fisher_invertible = false;  ///< identifiable: covariance is meaningful
  IdentifiabilityReport identifiability;
  std::vector<Diagnostics> diagnostics;  ///< of every measurement model, channel 0 first
  ModelFit model_fit;                    ///< the misfit gate's verdict on them
  bool poor_fit_accepted = false;        ///< poor, and accepted (request or config)
  std::string model_name, output_path, result_yaml;
  SelectionResult selection;  ///< model.free: auto only
  double selection_level = 0.0;
};

/// Runs a calibration; writes the result YAML (unless it has no path and
/// none is required) and the other configured outputs when the estimate is
/// usable (converged, or stopped early at a valid point: the result then
/// says so). The iteration log goes to `log`.
/// No usable estimate: throws Error with kExitNumericalFailure.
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
  /// The attitude of the log at the result's estimate (filtered, and
  /// RTS-smoothed), as `calibrate` writes output.orientation_csv; empty:
  /// not written. The problem is rebuilt from the result's `reproduce`
  /// section with the configuration it names (or config_path).
  std::string orientation_path, smoothed_orientation_path;
  std::string orientation_frame = "north_west_up";
  std::optional<std::string> config_path;
};
void ApplyCommand(const ApplyRequest& request);
/// How to read a log of the result's sensor: the result's `data_format`
/// (units and columns as calibrated), or for a result without it the `data`
/// section of config_arg or of reproduce.config; an Error naming the key
/// when neither is there (a log's units are never assumed). Without
/// with_columns the column map is dropped (a log written by pemcal itself).
LoadOptions ResultDataFormat(const ConfigNode& result,
                             const std::optional<std::string>& config_arg,
                             bool with_columns);

/// A result's problem rebuilt on a log (`report`, `apply --orientation`):
/// the configuration of its `reproduce` section (or config_arg), the log of
/// data_path read as that configuration says, the result's free blocks and
/// theta, and the frozen data weights recomputed there. Checks before any
/// work that output_path (described as output_role) is writable and none
/// of the inputs.
struct RebuiltProblem {
  std::string config_path;
  std::shared_ptr<const Sequence> log;
  std::unique_ptr<CalibrationProblem> problem;
  Eigen::VectorXd theta;
  bool refrozen = false;  ///< data weights recomputed at theta
};
RebuiltProblem RebuildProblem(const ConfigNode& result,
                              const std::optional<std::string>& config_arg,
                              const std::string& data_path,
                              const std::string& output_path,
                              const char* output_role);

/// The model plugin of a result file (its root): checks `pemcal_result: 1`,
/// a known `model` and a `parameters` section, throwing Error naming the
/// key otherwise.
std::unique_ptr<ModelPlugin> ResultModel(const ConfigNode& result);

/// The navigation frame of an orientation CSV: the model's own
/// (north-west-up: x along the horizontal field, z up) or east-north-up
/// (`output.orientation_frame`: north_west_up | east_north_up).
enum class OrientationFrame { kNorthWestUp, kEastNorthUp };
/// The CSV of a filtered attitude: t,qw,qx,qy,qz (q_nb, Hamilton, n the
/// chosen frame) and sd_x_deg,sd_y_deg,sd_z_deg (standard deviations of the
/// attitude error about the frame's axes, degrees).
std::string OrientationCsv(const std::vector<AttitudeSample>& attitude, OrientationFrame frame);

/// `pemcal report`: the HTML report of a result (apps/pemcal/report.cc).
/// The filter is run again at the result's estimate (its `reproduce`
/// section: the configuration, the free blocks and the full parameter
/// vector) on the log (`data`, or data_path), and the cost there must be the
/// result's: a different log or configuration is an error, not a report of
/// something else.
struct ReportRequest {
  std::string result_path, output_path;
  std::optional<std::string> data_path;    ///< overrides the result's `data`
  std::optional<std::string> config_path;  ///< overrides reproduce.config
  std::optional<int> threads;
};
void ReportCommand(const ReportRequest& request, std::ostream* log);

/// The report's HTML: the result file's figures and tables (its root node
/// `result`) and those that need the filter: `problem` (the one calibrated,
/// on `log`) evaluated at `theta` (full vector), whose diagnostics there
/// are `diagnostics` (problem.Diagnose(theta), computed once by the caller).
std::string BuildReportHtml(const ConfigNode& result,
                            const CalibrationProblem& problem,
                            const Eigen::VectorXd& theta,
                            const Diagnostics& diagnostics,
                            const Sequence& log);

struct ExportRequest {
  std::string result_path, format, output_path;
  /// The ROS topic the file names (kalibr, openvins; default /imu0); a
  /// format without a topic refuses it.
  std::optional<std::string> rostopic;
};
/// Writes the result in another tool's format (ModelPlugin::Export). When a
/// written file lacks a key the format's reader requires
/// (models/imu/imu_export.h, FormatRequirements), a warning naming the keys,
/// the reader and what to do goes to `log`; the file is written all the same.
void ExportCommand(const ExportRequest& request, std::ostream* log = nullptr);
/// "  name (model): description" per format of every model, for `pemcal list`.
std::string ExportFormatsText();

/// Text of `pemcal list`.
std::string ListText();

// Pieces of a calibration shared by `calibrate` and `compare`. Parsing
// functions record problems in the ConfigNode (ConfigNode::Finish reports
// them); the others throw Error.

/// The `model` section's plugin and its parsed options; both null when the
/// name is missing or unknown.
struct ModelChoice {
  std::string name;
  std::unique_ptr<ModelPlugin> plugin;
  std::unique_ptr<ModelConfig> config;
};
ModelChoice ParseModelSection(const ConfigNode& model);

/// An optimizer section (`optimizer`, or an entry of `compare.optimizers`):
/// name (default gauss_newton), derivatives (autodiff | numeric) and the
/// backend created from the section; null when the name is unknown.
struct OptimizerChoice {
  std::string name;
  DerivativeMethod derivatives = DerivativeMethod::kAutoDiff;
  std::unique_ptr<Optimizer> optimizer;
  /// Logs longer than 4x this many samples are first fitted on their first
  /// warm_start_samples samples; that estimate starts the full fit (0: off).
  int warm_start_samples = 100000;
  /// optimizer.threads: threads an evaluation may use (0: one per core
  /// this process may run on). Results are the same bits for any value
  /// (framework/lockstep_gram.h), so the default uses every core: the Xsens
  /// log takes 0.23 s on two against 0.36 s on one (README, Speed).
  int threads = 0;
};

/// The thread count to use: `requested` (--threads) when given, else the
/// configured one; 0 means one per core.
int EffectiveThreads(std::optional<int> requested, int configured);
OptimizerChoice ParseOptimizerSection(const ConfigNode& section);

/// The log to read: `override_path` if given, else data.path (required)
/// relative to the config file's folder.
std::string ParseDataPath(const ConfigNode& data,
                          const std::string& config_path,
                          const std::optional<std::string>& override_path);

/// The model's estimation problem for a log, after checking that some and
/// not too many parameters are free (errors name the config's `model` keys).
/// Call only after cfg.Finish() succeeded (model.plugin is then set).
std::unique_ptr<CalibrationProblem> CreateCalibrationProblem(const ModelChoice& model,
                                                             std::shared_ptr<const Sequence> log,
                                                             const ConfigNode& cfg);
/// The same for a plugin and one of its configurations (model selection).
std::unique_ptr<CalibrationProblem> CreateCalibrationProblem(const ModelPlugin& plugin,
                                                             const ModelConfig& config,
                                                             std::shared_ptr<const Sequence> log,
                                                             const ConfigNode& cfg);

/// Creates the folder of `path` if needed; throws Error if it cannot.
void EnsureParentFolder(const std::string& path);

/// Throws Error if the output file `output` (described as `what` in the
/// message) is one of `inputs`, so that no run overwrites its own input.
void CheckNotAnInput(const std::string& output,
                     const std::string& what,
                     const std::vector<std::string>& inputs);

/// `pemcal compare`: every optimizer of `compare.optimizers` on one log
/// (read from `data`, or simulated from `simulation` with compare.simulate:
/// true), all from the same start. Writes PREFIX.csv and PREFIX.md
/// (atomically) with one row per backend, prints the Markdown table to `out`
/// and progress to `log`. A backend that fails gives a row with its
/// termination; only configuration and input problems throw.
struct CompareRequest {
  std::string config_path;
  std::optional<std::string> data_path;      ///< overrides data.path (not with simulate: true)
  std::optional<std::string> output_prefix;  ///< overrides compare.output_prefix
  std::optional<int> threads;                ///< overrides every entry's threads
};

struct CompareRow {
  std::string label;    ///< `label` of the entry, else Summary::optimizer
  std::string backend;  ///< the registry name
  DerivativeMethod derivatives = DerivativeMethod::kAutoDiff;
  Summary summary;
  double wall_time_s = 0.0;        ///< around Minimize, measured by the command
  Eigen::VectorXd x;               ///< the free parameters at the end
  std::vector<double> rms_errors;  ///< per CompareOutcome::truth_blocks (simulated logs)
};

struct CompareOutcome {
  std::vector<CompareRow> rows;
  /// Free blocks with a known truth (simulated logs only): RMS error columns.
  std::vector<std::string> truth_blocks;
  bool simulated = false;
  std::string csv_path, markdown_path, csv, markdown;
};
CompareOutcome CompareCommand(const CompareRequest& request, std::ostream* log, std::ostream* out);

}  // namespace pemcal

#endif  // PEMCAL_APPS_PEMCAL_COMMANDS_H_
