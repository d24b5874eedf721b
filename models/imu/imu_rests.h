// What an IMU log's first rest says before any fit, and the checks that a
// log is what its configuration claims (a rest at the start, the declared
// units), shared by the IMU plugins.
//
// Units: accelerometer m/s^2, gyroscope rad/s (after data.units is
// applied), times s. Every check throws Error with the log's name, the time
// span it looked at and what to change (a unit key, a longer rest).
#ifndef PEMCAL_MODELS_IMU_IMU_RESTS_H_
#define PEMCAL_MODELS_IMU_IMU_RESTS_H_

#include <Eigen/Core>

#include "framework/sequence.h"
#include "framework/stationary.h"

namespace pemcal {
namespace imu {

/// The rests of the first part of a log and the nuisance estimates they give.
struct FirstRest {
  StationaryResult detection;  ///< the rest detector on the first part
  SampleRange rest;            ///< its first rest
  Eigen::Vector3d acc_mean;    ///< mean accelerometer of the first rest (m/s^2)
  /// Gyroscope bias estimate (rad/s) and both noise covariances: of every
  /// rest of the first part when pooled, else of the first rest; their
  /// diagonals at least 1e-8 (m/s^2)^2 and 1e-10 (rad/s)^2 (a quantised
  /// sensor can show no spread at rest).
  Eigen::Vector3d gyro_mean;
  Eigen::Matrix3d acc_noise_cov, gyro_noise_cov;
};

/// Detects the rests of the first part and estimates from them; checks that
/// the log is long enough, that its first rest is one (not a steady turn),
/// that the accelerometer reads about `gravity` there (else the unit is
/// wrong) and that the gyroscope is in rad/s (models/imu/log_units.h); a
/// time column whose sample period is implausible is reported first. Every
/// unit problem found is in the one Error.
FirstRest AnalyseFirstRest(const Sequence& seq,
                           const StationaryOptions& options,
                           bool pool_rests,
                           double gravity);

/// "0.1234": v with `precision` significant digits, for messages.
std::string FormatNumber(double v, int precision = 4);

}  // namespace imu
}  // namespace pemcal

#endif  // PEMCAL_MODELS_IMU_IMU_RESTS_H_
