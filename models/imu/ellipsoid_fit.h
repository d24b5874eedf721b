// The algebraic ellipsoid fit of a triaxial sensor's raw samples that all
// see one vector of constant norm in changing directions (the magnetometer
// turned through the local field): y = D x + o with |x| = 1, so the samples
// lie on the ellipsoid (y - o)^T M (y - o) = 1, M = (D D^T)^-1.
//
// Least squares on the quadric y^T A y + b^T y + c = 0 (10 coefficients, up
// to scale: the eigenvector of the smallest eigenvalue of the design
// scatter, after centring and scaling the samples), then o = -A^-1 b / 2 and
// M = A / (o^T A o - c). D is returned as the symmetric square root
// M^-1/2: the fit determines D only up to a rotation on the right (D Q gives
// the same ellipsoid), which the magnetometer model's misalignment settles.
// On noise-free samples the fit is exact.
//
// Guarded: the samples must not lie on a plane (turns about one axis only:
// every quadric through that conic fits), and A must be definite (else the
// samples lie on another kind of quadric: not one vector of constant norm).
// The separation of the smallest eigenvalue from the next is reported, not
// required: on real logs, whose field is not exactly constant, it ranges
// from 0.025 (undisturbed) to 0.39 (a magnet beside the sensor) while the fit
// is still the start the likelihood needs.
#ifndef PEMCAL_MODELS_IMU_ELLIPSOID_FIT_H_
#define PEMCAL_MODELS_IMU_ELLIPSOID_FIT_H_

#include <string>
#include <vector>

#include "framework/eigen_types.h"

namespace pemcal {
namespace imu {

struct EllipsoidFit {
  bool ok = false;
  std::string why;  ///< when not ok: what is missing, in words for the user
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();  ///< symmetric positive definite
  Eigen::Vector3d o = Eigen::Vector3d::Zero();
  /// Root mean square of |D^-1 (y - o)| - 1 over the samples (unit norm).
  double rms_residual = 0.0;
  /// Smallest over second-smallest eigenvalue of the design scatter: near 0
  /// when the samples fit one ellipsoid closely (noise-free: 0).
  double eigenvalue_ratio = 1.0;
  /// FitEllipsoidRobust: per sample, whether its window was kept (empty
  /// for FitEllipsoid: every sample), and how many windows were dropped.
  std::vector<char> kept;
  int dropped_windows = 0;
};

EllipsoidFit FitEllipsoid(const std::vector<Eigen::Vector3d>& samples);

/// The fit when part of the log sees another field (a magnet near the
/// sensor for a while, a steel desk): the samples are cut into windows of
/// window_s by their times t, each window's design scatter weighs the same
/// (a long rest is one direction, not thousands), and the window that fits
/// worst is dropped and the rest refitted until every kept window's RMS
/// norm residual is within the tolerance. Refused (the plain fit's result)
/// when that would drop half of the windows or more; the residual is over
/// the kept samples.
struct RobustEllipsoidOptions {
  double window_s = 5.0;
  /// 5 % of the field: undisturbed real logs show 1.5-3 % RMS per window
  /// (noise, field gradients of a room), a magnet near the sensor 20 % and
  /// more. A sensor whose noise alone is near 5 % of the field needs more.
  double tolerance = 0.05;
};
EllipsoidFit FitEllipsoidRobust(const std::vector<Eigen::Vector3d>& samples,
                                const std::vector<double>& t,
                                const RobustEllipsoidOptions& options = {});

/// The start when the turns do not determine the ellipsoid (too few
/// directions): the sphere |y - o| = r of the samples with keep[i] (all when
/// empty) by linear least squares, D = r I; or D = (median |y|) I, o = 0
/// when the sphere is not determined either. `why` says which ("sphere",
/// "median norm"); not ok only without samples.
EllipsoidFit FitSphereStart(const std::vector<Eigen::Vector3d>& samples,
                            const std::vector<char>& keep);

}  // namespace imu
}  // namespace pemcal

#endif  // PEMCAL_MODELS_IMU_ELLIPSOID_FIT_H_
