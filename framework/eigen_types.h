// Fixed-size Eigen aliases templated on the scalar T (double, Dual<N> or ceres::Jet).
#ifndef PEMCAL_FRAMEWORK_EIGEN_TYPES_H_
#define PEMCAL_FRAMEWORK_EIGEN_TYPES_H_

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace pemcal {

template <typename T, int N>
using Vec = Eigen::Matrix<T, N, 1>;
template <typename T, int R, int C>
using Mat = Eigen::Matrix<T, R, C>;
template <typename T>
using Vec3 = Vec<T, 3>;
template <typename T>
using Mat3 = Mat<T, 3, 3>;
template <typename T>
using Quat = Eigen::Quaternion<T>;

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_EIGEN_TYPES_H_
