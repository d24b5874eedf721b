#include "models/imu/imu_apply.h"

#include <Eigen/LU>

#include "framework/error.h"

namespace pemcal {
namespace imu {

Eigen::Matrix3d InverseOrThrow(const Eigen::Matrix3d& M, const std::string& where) {
  const Eigen::FullPivLU<Eigen::Matrix3d> lu(M);
  if (!lu.isInvertible()) {
    throw Error(where +
                ": the gain/misalignment matrix is singular (no inverse to calibrate with)");
  }
  return lu.inverse();
}

void ApplyInverseAffine(const Eigen::Matrix3d& M_inv,
                        const Eigen::Vector3d& b,
                        std::vector<Eigen::Vector3d>* samples) {
  for (Eigen::Vector3d& y : *samples) y = M_inv * (y - b);
}

Eigen::Matrix3d ReadMatrix(const ConfigNode& node, const std::string& key) {
  if (!node.Has(key)) node.AddError(key, "missing; expected a 3x3 matrix");
  return node.GetMatrix3(key, Eigen::Matrix3d::Identity());
}

Eigen::Vector3d ReadVector(const ConfigNode& node, const std::string& key) {
  if (!node.Has(key)) node.AddError(key, "missing; expected a list of 3 numbers");
  return node.GetVector(key, Eigen::Vector3d::Zero(), 3);
}

}  // namespace imu
}  // namespace pemcal
