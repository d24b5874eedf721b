// The accgyro model plugin: configuration, problem set-up from a log (rest
// detection and nuisance estimates), reporting, simulation and applying a
// result. The mathematics is in accgyro_model.h and accgyro_filter.h.
//
// YAML (section `model`, every key optional except name):
//   name: accgyro
//   gravity: 9.81                      # local |g|, m/s^2
//   free: [accelerometer.gain_misalignment, accelerometer.bias]   # or: auto
//   select: {level: 0.999, candidates: [gyroscope.bias, ...]}     # for free: auto
//   initial: {accelerometer: {gain_misalignment: [[..]], bias: [..]},
//             gyroscope: {gain_misalignment: [[..]]}}
//   (initial.accelerometer.lever_arm: [x, y, z] m, when known; a non-zero
//    or free lever arm turns the term on)
//   angular_acceleration_window_s: 0.2   # largest half-width of the dw/dt window
//   (free may list any block of accgyro_filter.h: the noise covariances,
//    the gyroscope bias and gain, the initial tilt)
//   motion_accel_sigma: 0.0            # m/s^2, extra accelerometer noise s.d.
//                                      # on samples the detector flags as moving
//   motion_detector: stationary        # stationary: not at rest by the rest
//                                      # detector on the raw log (fixed);
//                                      # calibrated: see MotionMask below,
//                                      # recomputed at every outer iteration
//   motion_threshold_sigma: 5.0        # calibrated detector threshold, in noise s.d.
//   robust: {loss: gaussian, dof: 4, huber_threshold: 3.0,
//            max_outer_iterations: 10, weight_tolerance: 0.01}
//                                      # framework/robust.h; gaussian|student_t|huber
//   pool_rests: true                   # b_g, Sigma_g, Sigma_a from every rest
//                                      # (false: the first rest only)
//   hold_attitude_at_rest: true        # no gyroscope integration inside rests
//   stationary: {window_s: 0.5, threshold_factor: 3.0, min_duration_s: 0.5}
//   saturation: {min_run: 3, min_sigma: 20}   # framework/saturation.h; min_run 0: off
// (section `simulation`, for `pemcal simulate`: see accgyro_simulator.h)
#ifndef PEMCAL_MODELS_ACCGYRO_ACCGYRO_PLUGIN_H_
#define PEMCAL_MODELS_ACCGYRO_ACCGYRO_PLUGIN_H_

#include <memory>

#include "framework/block_table.h"
#include "framework/ekf.h"
#include "framework/model_plugin.h"
#include "framework/robust.h"
#include "framework/saturation.h"
#include "framework/stationary.h"
#include "models/accgyro/accgyro_filter.h"

namespace pemcal {
namespace accgyro {

struct AccGyroConfig : public ModelConfig {
  double gravity = 9.81;
  std::vector<std::string> free = {"accelerometer.gain_misalignment", "accelerometer.bias"};
  Eigen::Matrix3d initial_gain = Eigen::Matrix3d::Identity();
  Eigen::Vector3d initial_acc_bias = Eigen::Vector3d::Zero();
  Eigen::Matrix3d initial_gyro_gain = Eigen::Matrix3d::Identity();
  Eigen::Vector3d initial_lever_arm = Eigen::Vector3d::Zero();  ///< m, body frame
  /// model.start: static (the default unless initial D or b_a are given):
  /// with D and b_a free, they start from the static multi-position fit of
  /// the rests' mean accelerometer (models/imu/sphere_fit.h) when the rests
  /// determine it; initial: from initial_gain and initial_acc_bias.
  bool static_start = true;
  /// Start of the motion noise s.d. (m/s^2); 0: the block's default start,
  /// and the term off unless the block is free.
  double initial_motion_noise_sd = 0.0;
  /// Largest half-width (s) of the local-slope window for dw/dt; it narrows
  /// to 1/8 of this where the rate curves (framework/local_slope.h). 0.2 s:
  /// measured on simulated 4 s hand turns (40 runs, sigma_g = 0.006 rad/s),
  /// the RMSE of b_a is 0.0072 / 0.0044 / 0.0036 / 0.0033 m/s^2 with fixed
  /// half-widths of 0.025 / 0.05 / 0.1 / 0.2 s and 0.0105 at 0.3 s, where the
  /// curvature error takes over; fast turns take the narrow end.
  double angular_acceleration_window_s = 0.2;
  double motion_accel_sigma = 0.0;
  /// Whether the motion mask comes from the calibrated norm and rate at the
  /// current estimate (true) or from the rest detector on the raw log.
  bool calibrated_motion_detector = false;
  double motion_threshold_sigma = 5.0;
  RobustOptions robust;
  /// b_g, Sigma_g and Sigma_a from every rest of the first part (true) or
  /// from the first rest only (false: the poster's procedure).
  bool pool_rests = true;
  /// Inside a rest the body does not turn: hold the attitude instead of
  /// integrating the gyroscope (whose rest samples enter the rest likelihood).
  bool hold_attitude_at_rest = true;
  StationaryOptions stationary;
  /// Clipped samples (framework/saturation.h): an accelerometer sample is
  /// left out; a gyroscope sample gets attitude noise about its clipped axis
  /// (SetUpAccGyro).
  SaturationOptions saturation;
  EkfOptions ekf;
  /// model.free: auto: the blocks beyond D and b_a are chosen by
  /// likelihood-ratio tests (optimizers/model_selection.h), trying
  /// select_candidates in order at select_level.
  bool select = false;
  std::vector<std::string> select_candidates;
  double select_level = 0.999;
  /// Also require BIC's penalty dof ln n (model.select.bic).
  bool select_bic = true;
};

/// The candidates `model.free: auto` tries, in order (see the .cc for why).
std::vector<std::string> DefaultSelectionCandidates();

/// theta moved into the frame gauge of a fit with both gains free: D = U Q
/// with U upper triangular (positive diagonal) and Q a rotation becomes U,
/// with G Q^T and Q r, the same model in the body frame turned by Q
/// (accgyro_plugin.cc, SetUpAccGyro). theta unchanged when D is already
/// upper triangular or Q would be a reflection.
Eigen::VectorXd ToUpperTriangularGauge(const Eigen::VectorXd& theta);

/// Reads and validates the `model` section (errors go to the ConfigNode).
/// `blocks`: the table whose names `free` may list (default: accgyro's; a
/// model that extends accgyro passes its own, and reads its own keys).
AccGyroConfig ParseAccGyroConfig(const ConfigNode& model, const BlockTable* blocks = nullptr);

/// The filter definition and the initial parameters for a log: detects the
/// first rest, estimates b_g, Sigma_g, Sigma_a and the initial tilt from it.
/// Throws Error when the log has no usable rest or its units look wrong.
struct AccGyroSetup {
  std::shared_ptr<AccGyroFilter> filter;
  ParameterLayout layout;
  SampleRange rest;  ///< the first rest (sample indices)
  StationaryResult detection;
  /// Where D and b_a start (the static fit, or why it was not used).
  std::string start_note;
  /// Samples taken out of rests as knocks (framework/stationary.h), of every part.
  std::vector<int> knocks;
  /// The rests of every part (the first part's is `detection`): the static
  /// start's poses, the report's norm figures and the rest-norm checks.
  std::vector<SampleRange> rests;
  /// The clipped samples of each sensor.
  Saturation acc_saturation, gyro_saturation;
};
AccGyroSetup SetUpAccGyro(const AccGyroConfig& config, std::shared_ptr<const Sequence> log);

/// The calibrated motion detector: sample k moves when, at theta,
///   |G^-1 (y_g - b_g)| > k_sigma * sigma_g   or
///   | |D^-1 (y_a - b_a)| - g | > k_sigma * sigma_a,
/// with sigma the mean per-axis noise s.d. of Sigma_g, Sigma_a in theta. The
/// rate flags are widened by half a detector window on each side (a hand turn
/// starts and ends with small rates); the norm flags are not, so that a spike
/// in the accelerometer norm inflates its own sample only.
std::vector<char> MotionMask(const AccGyroConfig& config,
                             const AccGyroFilter& filter,
                             const Eigen::VectorXd& theta);

/// Whether the configuration has theta-dependent accelerometer weights: a
/// robust loss, or the calibrated motion detector with a motion noise.
bool HasFrozenWeights(const AccGyroConfig& config);

/// Recomputes the frozen weights of `filter` at theta: the motion mask
/// (calibrated detector only; held when smooth_only, since a flag that flips
/// between nearby points would dominate a difference quotient) and the
/// robust weights of the accelerometer innovations. Returns the largest
/// change of a weight w = 1 / noise_scale, or 1 when a sample's motion flag
/// changed; +infinity when the filter cannot be run at theta (the robust
/// weights are then left as they were).
double RefreezeAccGyro(const AccGyroConfig& config,
                       const Eigen::VectorXd& theta,
                       AccGyroFilter* filter,
                       bool smooth_only = false);

/// The result's quantities of the accgyro blocks at theta (the covariances,
/// not their Cholesky parameters; G, r, s_m when used; the initial
/// orientation of the first part).
std::vector<NamedValue> ReportAccGyro(const AccGyroFilter& filter,
                                      const ParameterLayout& layout,
                                      const Eigen::VectorXd& theta);
/// What to record to determine a weak direction of these free entries.
std::string AccGyroAdvice(const std::vector<std::string>& entries);
/// The report's accelerometer figures at theta (models/imu/imu_report.h),
/// with the rests of every part of the set-up's log.
std::vector<ReportFigure> AccGyroFigures(const AccGyroSetup& setup,
                                         const AccGyroConfig& config,
                                         const Eigen::VectorXd& theta);
/// The fit checks at theta (accgyro_checks.cc): the rest norms before and
/// after calibration (models/imu/rest_norm.h), as rest_norm.* entries.
std::vector<NamedValue> AccGyroFitChecks(const AccGyroSetup& setup,
                                         const AccGyroConfig& config,
                                         const Eigen::VectorXd& theta);
/// Calibrated accelerometer and gyroscope samples from a result's
/// `parameters` section: D^-1 (y_a - b_a), G^-1 (y_g - b_g).
Sequence ApplyAccGyro(const ConfigNode& parameters, const Sequence& log);

/// Registers "accgyro".
void RegisterAccGyro(ModelRegistry* registry);

}  // namespace accgyro
}  // namespace pemcal

#endif  // PEMCAL_MODELS_ACCGYRO_ACCGYRO_PLUGIN_H_
