// Applying an affine sensor calibration y = M x + b to raw samples: the
// calibrated sample is x = M^-1 (y - b), with M a gain/misalignment matrix
// (dimensionless) and b a bias in the samples' unit. Shared by the IMU
// plugins' Apply (accelerometer D, b_a; gyroscope G, b_g; magnetometer).
#ifndef PEMCAL_MODELS_IMU_IMU_APPLY_H_
#define PEMCAL_MODELS_IMU_IMU_APPLY_H_

#include <Eigen/Core>
#include <string>
#include <vector>

#include "framework/config.h"

namespace pemcal {
namespace imu {

/// M^-1; throws Error "<where>: the matrix is singular" otherwise.
Eigen::Matrix3d InverseOrThrow(const Eigen::Matrix3d& M, const std::string& where);

/// samples[k] = M_inv (samples[k] - b) for every k.
void ApplyInverseAffine(const Eigen::Matrix3d& M_inv,
                        const Eigen::Vector3d& b,
                        std::vector<Eigen::Vector3d>* samples);

/// The 3x3 matrix / 3-vector `key` of a result's section; a missing key is
/// reported to the node (ThrowIfErrors() raises it).
Eigen::Matrix3d ReadMatrix(const ConfigNode& node, const std::string& key);
Eigen::Vector3d ReadVector(const ConfigNode& node, const std::string& key);

}  // namespace imu
}  // namespace pemcal

#endif  // PEMCAL_MODELS_IMU_IMU_APPLY_H_
