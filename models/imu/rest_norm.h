// The rest-norm check of an accelerometer calibration, shared by the IMU
// plugins (CalibrationProblem::FitChecks) and the report's norm figures.
//
// At rest a perfect accelerometer reads the specific force of gravity, of
// norm g in every attitude; the check is how far the rests' norms are from g
// before (|y_a| - g) and after (|D^-1 (y_a - b_a)| - g) calibration.
//
// Per-rest means, not samples: each rest contributes the norm of its mean
// reading, and the RMS is over the rests. The sample noise (about 0.02 m/s^2
// per axis on a consumer MEMS part) would otherwise dominate both figures and
// hide the calibration's error, which no calibration reduces; and every rest
// weighs the same, since each is one gravity direction (a long first rest
// would otherwise outweigh the others). Units: m/s^2.
#ifndef PEMCAL_MODELS_IMU_REST_NORM_H_
#define PEMCAL_MODELS_IMU_REST_NORM_H_

#include <Eigen/Core>
#include <limits>
#include <vector>

#include "framework/model_plugin.h"
#include "framework/sequence.h"
#include "framework/stationary.h"

namespace pemcal {
namespace imu {

struct RestNorms {
  int rests = 0;  ///< rests of at least one sample inside the log
  /// RMS over the rests of |mean y_a| - g and of |D^-1 (mean y_a - b_a)| - g
  /// (NaN without a rest).
  double rms_raw = std::numeric_limits<double>::quiet_NaN();
  double rms_calibrated = std::numeric_limits<double>::quiet_NaN();
  /// The s.d. of the calibrated norm of single samples about g, over every
  /// rest sample: the noise band a figure of the norm must show (NaN without
  /// a rest).
  double sample_sd_calibrated = std::numeric_limits<double>::quiet_NaN();
};

/// The figures of the rests `rests` (sample indices into `log`; empty or
/// out-of-range ones are skipped) at D (invertible) and b_a.
RestNorms ComputeRestNorms(const Sequence& log,
                           const Eigen::Matrix3d& D,
                           const Eigen::Vector3d& b_a,
                           double gravity,
                           const std::vector<SampleRange>& rests);

/// The figures as the result's diagnostics entries: rest_norm.rms_raw,
/// rest_norm.rms_calibrated (m/s^2) and rest_norm.rests; none without a rest.
std::vector<NamedValue> RestNormChecks(const RestNorms& norms);

}  // namespace imu
}  // namespace pemcal

#endif  // PEMCAL_MODELS_IMU_REST_NORM_H_
