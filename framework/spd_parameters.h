// Unconstrained parameters of a symmetric positive definite N x N matrix
// (a noise covariance): Sigma = L L^T with L lower triangular, its diagonal
// stored as logarithms (so positive for any value) and its strict lower
// triangle as it is, row by row: (1,0), (2,0), (2,1), ... Every real vector
// of N (N + 1) / 2 numbers is a valid covariance, so an optimizer can move a
// noise block freely; the map is one-to-one onto the SPD matrices.
#ifndef PEMCAL_FRAMEWORK_SPD_PARAMETERS_H_
#define PEMCAL_FRAMEWORK_SPD_PARAMETERS_H_

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cmath>

namespace pemcal {

/// Sigma = L L^T from log diag L (N values at log_sd) and the strict lower
/// triangle of L (N (N - 1) / 2 values at offdiag, row by row).
template <int N, typename T>
Eigen::Matrix<T, N, N> CovarianceFromCholesky(const T* log_sd, const T* offdiag) {
  using std::exp;
  Eigen::Matrix<T, N, N> L = Eigen::Matrix<T, N, N>::Zero();
  for (int i = 0; i < N; ++i) L(i, i) = exp(log_sd[i]);
  int k = 0;
  for (int r = 1; r < N; ++r) {
    for (int c = 0; c < r; ++c) L(r, c) = offdiag[k++];
  }
  return L * L.transpose();
}

/// The inverse map: (log diag L, strict lower L row by row) of a positive
/// definite Sigma, N (N + 1) / 2 values.
template <int N>
Eigen::Matrix<double, N*(N + 1) / 2, 1> CholeskyParameters(
    const Eigen::Matrix<double, N, N>& covariance) {
  const Eigen::Matrix<double, N, N> L = covariance.llt().matrixL();
  Eigen::Matrix<double, N*(N + 1) / 2, 1> p;
  for (int i = 0; i < N; ++i) p[i] = std::log(L(i, i));
  int k = N;
  for (int r = 1; r < N; ++r) {
    for (int c = 0; c < r; ++c) p[k++] = L(r, c);
  }
  return p;
}

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_SPD_PARAMETERS_H_
