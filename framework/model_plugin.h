// What a model plugin gives the application (run-time, double only).
//
// A plugin is found by its YAML name in the ModelRegistry. The application
// drives it in two phases so that every configuration problem is reported
// before any work starts:
//   1. ParseCalibration(model section) / ParseSimulation(simulation section)
//      read and validate the plugin's own keys (and nothing else);
//   2. after ConfigNode::Finish(), CreateProblem(config, log) builds the
//      estimation problem (layout, objective, diagnostics, reporting) and a
//      Simulator produces logs with known truth.
// Optimizers never see any of this: they get only an Objective.
#ifndef PEMCAL_FRAMEWORK_MODEL_PLUGIN_H_
#define PEMCAL_FRAMEWORK_MODEL_PLUGIN_H_

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "framework/config.h"
#include "framework/objective.h"
#include "framework/parameter_layout.h"
#include "framework/registry.h"
#include "framework/report_figure.h"
#include "framework/sequence.h"

namespace pemcal {

/// A reported quantity: a dotted name ("gyroscope.bias"), a shape and
/// row-major values. Parameter blocks and derived quantities alike.
struct NamedValue {
  std::string name;
  int rows = 1, cols = 1;
  Eigen::VectorXd values;
  /// Of every entry, for the result's `units` section ("1": dimensionless;
  /// "": not stated, then the unit of the parameter block of that name).
  /// The initializer keeps the four-member aggregate initializations free
  /// of -Wmissing-field-initializers.
  std::string unit = "";
};

/// Filter-consistency figures of a fit (docs/theory.md section 6.6), of one
/// measurement model (channel) of the filter.
struct Diagnostics {
  std::string channel;  ///< the measurement model's name ("accelerometer", "magnetometer")
  int measurement_dim = 0;
  long samples = 0;
  double mean_nis = 0.0;            ///< mean of e^T S^-1 e; expect measurement_dim
  double fraction_above_999 = 0.0;  ///< share of samples with NIS above chi2(0.999)
  /// Whiteness: the largest |autocorrelation| of any component of the
  /// whitened innovations L^-1 e at lags min_lag, min_lag + lag_step, ...,
  /// max_lag (innovations of this channel; 10-100 ms of the log,
  /// framework/model_fit.h WhitenessLags); a white sequence stays below autocorrelation_bound =
  /// 3 / sqrt(samples) (about 3 s.d.).
  double max_autocorrelation = 0.0;
  double autocorrelation_bound = 0.0;
  int min_lag = 1, max_lag = 10, lag_step = 1;
  /// NIS of every innovation, in filter order, and the log sample it
  /// belongs to (for the report's NIS-over-time figure).
  std::vector<int> nis_sample;
  std::vector<double> nis;
};

/// The filtered attitude at one sample (models whose state is an attitude).
struct AttitudeSample {
  double t = 0.0;                                         ///< s
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();  ///< q_nb, after the sample's updates
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();   ///< of its error, navigation frame, rad^2
};

enum class AttitudeEstimate { kFiltered, kSmoothed };

enum class DerivativeMethod { kAutoDiff, kNumeric };

/// Opaque, validated model options (phase 1 result).
class ModelConfig {
 public:
  virtual ~ModelConfig() = default;
};

class CalibrationProblem {
 public:
  virtual ~CalibrationProblem() = default;
  /// Full parameter layout with initial values and free flags.
  virtual const ParameterLayout& layout() const = 0;
  virtual std::unique_ptr<Objective> MakeObjective(DerivativeMethod method) const = 0;
  /// The diagnostics of channel 0 (the first measurement model) at theta.
  virtual Diagnostics Diagnose(const Eigen::VectorXd& theta) const = 0;
  /// The diagnostics of every measurement model at theta, channel 0 first.
  virtual std::vector<Diagnostics> DiagnoseChannels(const Eigen::VectorXd& theta) const {
    return {Diagnose(theta)};
  }
  /// Every quantity of the result's `parameters:` section at theta.
  virtual std::vector<NamedValue> Report(const Eigen::VectorXd& theta) const = 0;
  /// Extra top-level result fields (e.g. the stationary segment), as YAML text
  /// lines at indentation 0.
  virtual std::vector<NamedValue> Extras() const { return {}; }
  /// Checks of the calibration at theta (full vector) that the filter's
  /// innovations do not give, in the result's `diagnostics:` section (names
  /// below it, e.g. the IMU models' "rest_norm.rms_raw"); none by default.
  virtual std::vector<NamedValue> FitChecks(const Eigen::VectorXd& /*theta*/) const { return {}; }
  /// One paragraph for stderr on what the model found before estimation.
  virtual std::string Preamble() const { return ""; }
  /// What motion or recording would determine a weak direction that involves
  /// these free entries (names as ParameterLayout::FreeEntryNames()).
  virtual std::string Advice(const std::vector<std::string>& /*entries*/) const {
    return "record a longer log with more varied motion";
  }
  /// The model's own figures of the HTML report at theta (full vector), in
  /// the order shown, before the figures every model gets (NIS over time,
  /// cost per iteration, correlations, identifiability).
  virtual std::vector<ReportFigure> Figures(const Eigen::VectorXd& /*theta*/) const { return {}; }
  /// The attitude of every sample at theta (full vector), in the model's
  /// navigation frame (z up): filtered (causal, from the samples up to each
  /// one) or RTS-smoothed (from the whole log); false when the model has
  /// none or the filter cannot be run there.
  virtual bool Attitude(const Eigen::VectorXd& /*theta*/,
                        AttitudeEstimate /*estimate*/,
                        std::vector<AttitudeSample>* /*out*/) const {
    return false;
  }
  /// What to try when the fitted model does not describe the log
  /// (framework/model_fit.h).
  virtual std::string MisfitAdvice() const {
    return "free more parameter blocks, or use a robust loss";
  }

  // --- Frozen, theta-dependent data weights (framework/robust.h) ---
  // Robust likelihoods and motion masks depend on theta. They are held fixed
  // during one minimisation, so that the optimizer sees a smooth cost, and
  // recomputed at its estimate between minimisations
  // (optimizers/frozen_weights.h drives this). A problem without such
  // weights keeps the defaults and is minimised once.

  /// Outer iterations at most (0: the weights never change).
  virtual int MaxOuterIterations() const { return 0; }
  /// Converged when no weight changes by more than this.
  virtual double WeightTolerance() const { return 0.0; }
  /// Puts every weight back to its start value (before any Refreeze).
  virtual void ResetFrozenWeights() {}
  /// Recomputes the weights at theta (full parameter vector); returns the
  /// largest change of any weight, or +infinity when they cannot be
  /// recomputed there (the old weights are kept). Objectives made earlier see
  /// the new weights.
  virtual double Refreeze(const Eigen::VectorXd& /*theta*/) { return 0.0; }
  /// As Refreeze, but only the weights that vary smoothly with theta (robust
  /// weights); discrete ones (a motion mask) are held. Derivatives of the
  /// refrozen estimate (the sandwich's bread) use it, since a flag that flips
  /// between two nearby points would dominate a difference quotient.
  virtual double RefreezeSmooth(const Eigen::VectorXd& theta) { return Refreeze(theta); }
  /// Whether some frozen weights vary smoothly with theta (robust weights),
  /// so that the estimate's covariance needs their derivative (the
  /// sandwich); false when the only ones are discrete (a mask, a gate).
  virtual bool HasSmoothWeights() const { return MaxOuterIterations() > 0; }
};

/// Automatic model selection (optimizers/model_selection.h): the blocks
/// every candidate model frees, and the candidates tried in order, each a
/// group of blocks added to the model kept so far.
struct SelectionCandidate {
  std::string name;                 ///< as printed and in the result
  std::vector<std::string> blocks;  ///< parameter blocks it frees
};
struct SelectionPlan {
  bool enabled = false;
  std::vector<std::string> base;
  std::vector<SelectionCandidate> candidates;
  double level = 0.999;  ///< of the likelihood-ratio test
  /// Also require 2 dV > dof ln(n), n the measurement samples (BIC's
  /// penalty): see optimizers/model_selection.h.
  bool bic = true;
};

class Simulator {
 public:
  virtual ~Simulator() = default;
  /// A simulated log and its true parameters (same names as Report()).
  virtual Sequence Run(std::uint64_t seed, std::vector<NamedValue>* truth) const = 0;
};

class ModelPlugin {
 public:
  virtual ~ModelPlugin() = default;
  virtual std::unique_ptr<ModelConfig> ParseCalibration(const ConfigNode& model) const = 0;
  virtual std::unique_ptr<CalibrationProblem> CreateProblem(
      const ModelConfig& config, std::shared_ptr<const Sequence> log) const = 0;
  virtual std::unique_ptr<Simulator> ParseSimulation(const ConfigNode& model,
                                                     const ConfigNode& simulation) const = 0;
  /// Applies a result's `parameters:` section to a log (calibrated samples).
  virtual Sequence Apply(const ConfigNode& parameters, const Sequence& log) const = 0;
  /// Names and descriptions of the parameter blocks, for `pemcal list`.
  virtual std::vector<std::string> BlockNames() const = 0;
  /// How Apply turns raw samples into calibrated ones, for the result's
  /// header ("accelerometer: D^-1 (y_a - b_a); ..."); empty: not said.
  virtual std::string CalibratedOutput() const { return ""; }

  // --- Exporters (`pemcal export`) ---
  /// The file formats of other tools a result of this model can be written
  /// in ("kalibr", ...), each with a one-line description; empty: none.
  virtual std::vector<std::pair<std::string, std::string>> ExportFormats() const { return {}; }
  /// The files of one of ExportFormats() for a whole result file (`result`:
  /// its root), as (suffix, text): the suffix is appended to the output path
  /// (empty for a one-file format). Missing or unusable keys are reported to
  /// the node and thrown (ConfigNode::ThrowIfErrors), or thrown as Error.
  virtual std::vector<std::pair<std::string, std::string>> Export(const ConfigNode& result,
                                                                  const std::string& format) const {
    static_cast<void>(result);
    static_cast<void>(format);
    return {};
  }

  // --- Automatic model selection (model.free: auto) ---
  /// The plan of a configuration; disabled unless it asks for selection.
  virtual SelectionPlan Selection(const ModelConfig& /*config*/) const { return {}; }
  /// A copy of `config` with exactly `free` free, starting from the full
  /// parameter vector `theta` of a fit of a related configuration (same log,
  /// other free blocks) when given, moved into the new configuration's gauge
  /// when it has one; *start receives that start (full theta of the new
  /// problem's layout) when theta and start are given.
  virtual std::unique_ptr<ModelConfig> WithFreeBlocks(const ModelConfig& /*config*/,
                                                      const std::vector<std::string>& /*free*/,
                                                      const Eigen::VectorXd* /*theta*/,
                                                      Eigen::VectorXd* /*start*/) const {
    return nullptr;
  }
};

using ModelRegistry = Registry<ModelPlugin>;

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_MODEL_PLUGIN_H_
