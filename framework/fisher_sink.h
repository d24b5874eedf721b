// Accumulates the Fisher information from the innovations of a Jet pass.
//
// For each sample the derivative lanes of e_t and S_t (one lane per free
// parameter) are whitened with the Cholesky factor L of S_t:
//   de~ = L^-1 de,  dS~ = L^-1 dS L^-T,
// and stacked into G_t = [de~ ; sqrt(1/2) diag(dS~) ; strict lower(dS~)], so
// that G_t^T G_t = de^T S^-1 de + 1/2 tr(S^-1 dS_i S^-1 dS_j). The sum over t
// is the Fisher information (THEORY.md section 5.1). O(1) memory.
#ifndef PEMCAL_FRAMEWORK_FISHER_SINK_H_
#define PEMCAL_FRAMEWORK_FISHER_SINK_H_

#include <cmath>

#include <ceres/jet.h>

#include "framework/ekf.h"

namespace pemcal {

/// Fills the rows of G_t for one innovation; returns the lane matrix.
template <int N, int M>
Eigen::Matrix<double, M + M*(M + 1) / 2, N> FisherRows(
    const Innovation<ceres::Jet<double, N>, M>& inn) {
  constexpr int K = M + M * (M + 1) / 2;
  Mat<double, M, M> L;
  Mat<double, M, N> de;
  for (int a = 0; a < M; ++a) {
    for (int b = 0; b < M; ++b) L(a, b) = inn.L(a, b).a;
    de.row(a) = inn.e[a].v.transpose();
  }
  Eigen::Matrix<double, K, N> G;
  G.template topRows<M>() = SolveLower<double, M, N>(L, de);
  const double root_half = std::sqrt(0.5);
  for (int j = 0; j < N; ++j) {
    Mat<double, M, M> dS;
    for (int a = 0; a < M; ++a) {
      for (int b = 0; b < M; ++b) dS(a, b) = inn.S(a, b).v[j];
    }
    const Mat<double, M, M> X = SolveLower<double, M, M>(L, dS);                    // L^-1 dS
    const Mat<double, M, M> A = SolveLower<double, M, M>(L, Mat<double, M, M>(X.transpose()));  // L^-1 dS L^-T
    int row = M;
    for (int a = 0; a < M; ++a) G(row++, j) = root_half * A(a, a);
    for (int a = 0; a < M; ++a) {
      for (int b = 0; b < a; ++b) G(row++, j) = A(a, b);
    }
  }
  return G;
}

template <int N>
class FisherSink {
 public:
  FisherSink() { fisher_.setZero(); }
  template <int M>
  void operator()(int /*k*/, const Innovation<ceres::Jet<double, N>, M>& inn) {
    const auto G = FisherRows<N, M>(inn);
    fisher_.noalias() += G.transpose() * G;
  }
  const Eigen::Matrix<double, N, N>& fisher() const { return fisher_; }

 private:
  Eigen::Matrix<double, N, N> fisher_;
};

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_FISHER_SINK_H_
