// The static multi-position fit of a triaxial sensor that sees a vector of
// known, constant norm at every rest: the accelerometer (gravity g), later
// the magnetometer (the local field). For rest means y_j (sensor units),
//
//   minimise  sum_j n_j ( |T (y_j - b)| - r )^2,   T upper triangular (6), b (3),
//
// n_j the number of samples in rest j (the precision of its mean). T = D^-1
// is the calibration of y = D x + b with |x| = r; upper triangular is the
// frame gauge of a norm-only fit (any rotation Q gives |Q T (y - b)| = |T (y -
// b)|): the sensor's x axis and x-y plane define the frame. This is the
// multi-position calibration of Skog and Handel (2006) and Tedaldi et al.
// (2014, imu_tk); pemcal uses it only as the start of the likelihood fit,
// where it puts D and b near the optimum so that the filter's Gauss-Newton
// begins in the quadratic region (fewer passes over the log).
//
// Levenberg-Marquardt from T = I r / |mean of the y_j|, b = 0; the result
// says whether the rests determine all nine numbers (at least 10 rests, a
// well-conditioned J^T J) and fit them (root-mean-square residual).
#ifndef PEMCAL_MODELS_IMU_SPHERE_FIT_H_
#define PEMCAL_MODELS_IMU_SPHERE_FIT_H_

#include <string>
#include <vector>

#include "framework/eigen_types.h"

namespace pemcal {
namespace imu {

struct SphereFit {
  bool ok = false;  ///< the fit converged and every parameter is determined
  std::string why;  ///< when not ok: what was missing
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();  ///< T^-1, upper triangular
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  double rms_residual = 0.0;  ///< sqrt(sum n_j e_j^2 / sum n_j), units of r
  int iterations = 0;
};

/// The fit of rest means `means` with sample counts `counts` to the norm r.
SphereFit FitSphere(const std::vector<Eigen::Vector3d>& means,
                    const std::vector<int>& counts,
                    double r);

}  // namespace imu
}  // namespace pemcal

#endif  // PEMCAL_MODELS_IMU_SPHERE_FIT_H_
