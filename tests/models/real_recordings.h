// What the real-recording tests (real_recordings_test.cc,
// real_recordings_mpu9150_test.cc) share: a calibration in pemcal's model,
// y_a = D f + b_a, y_g = G omega + b_g, taken from a result or converted from
// a peer's, and the checks every recording must pass whoever calibrated it.
#ifndef PEMCAL_TESTS_MODELS_REAL_RECORDINGS_H_
#define PEMCAL_TESTS_MODELS_REAL_RECORDINGS_H_

#include <Eigen/Core>
#include <cmath>
#include <string>
#include <vector>

#include "apps/pemcal/commands.h"

namespace pemcal {
namespace real_recordings {

constexpr double kDeg = M_PI / 180.0;

/// Calibrates with `config` (relative to the repository root), the result
/// file in a temporary directory.
CalibrationOutcome CalibrateConfig(const std::string& config);

struct Calibration {
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  Eigen::Vector3d b_a = Eigen::Vector3d::Zero();
  Eigen::Matrix3d G = Eigen::Matrix3d::Identity();
  Eigen::Vector3d b_g = Eigen::Vector3d::Zero();
};

Calibration Estimate(const CalibrationOutcome& out);

/// Noise s.d. of one gyroscope sample (from the estimate's covariance), per axis.
Eigen::Vector3d GyroNoiseSd(const CalibrationOutcome& out);

/// Standard error (inverse Fisher information) of theta[index]; 0 when fixed.
double StdErr(const CalibrationOutcome& out, int index);

/// Every rest of every part (the default detector, as in the configs).
std::vector<std::vector<SampleRange>> Rests(const Sequence& log);

Eigen::Vector3d MeanAcc(const Sequence& log, const SampleRange& r);

/// What pemcal's calibration of a log scored on this release, in the figures
/// ExpectPhysicallyCalibrated prints: the RMS deviation of the calibrated rest
/// norms from g (m/s^2) and the RMS error of the tilt carried from rest to
/// rest (deg; 0: the gyroscope is not checked).
struct Measured {
  double spread;
  double tilt_deg;
};

/// Checks the calibration `out` of its log against the physics, the peer's
/// calibration `peer` and the figures `measured` (see the definition).
void ExpectPhysicallyCalibrated(const CalibrationOutcome& out,
                                const Calibration& peer,
                                double g,
                                const Measured& measured);

}  // namespace real_recordings
}  // namespace pemcal

#endif  // PEMCAL_TESTS_MODELS_REAL_RECORDINGS_H_
