// Accumulates the Fisher information from the innovations of a Jet pass.
//
// For each sample the derivative lanes of e_t and S_t (one lane per free
// parameter) are whitened with the Cholesky factor L of S_t:
//   de~ = L^-1 de,  dS~ = L^-1 dS L^-T,
// and stacked into G_t = [de~ ; sqrt(1/2) diag(dS~) ; strict lower(dS~)], so
// that G_t^T G_t = de^T S^-1 de + 1/2 tr(S^-1 dS_i S^-1 dS_j). The sum over t
// is the Fisher information (docs/theory.md section 5.1). O(1) memory.
//
// Speed: L^-1 is formed once per sample, and the whitening works on whole
// rows of N lanes (one row per entry of e or S) instead of one lane at a
// time. The rows of several samples are buffered and folded into the sum by
// one fixed-size product (framework/buffered_gram.h).
#ifndef PEMCAL_FRAMEWORK_FISHER_SINK_H_
#define PEMCAL_FRAMEWORK_FISHER_SINK_H_

#include <cmath>

#include <ceres/jet.h>

#include "framework/buffered_gram.h"
#include "framework/ekf.h"

namespace pemcal {

/// Fills the rows of G_t for one innovation; returns the lane matrix.
template <int N, int M>
Eigen::Matrix<double, M + M*(M + 1) / 2, N> FisherRows(
    const Innovation<ceres::Jet<double, N>, M>& inn) {
  constexpr int K = M + M * (M + 1) / 2;
  using Row = Eigen::Matrix<double, 1, N>;
  Mat<double, M, M> L;
  for (int a = 0; a < M; ++a) {
    for (int b = 0; b < M; ++b) L(a, b) = inn.L(a, b).a;
  }
  // L^-1, lower triangular (the entries above the diagonal come out 0).
  const Mat<double, M, M> Li = SolveLower<double, M, M>(L, Mat<double, M, M>::Identity());

  Eigen::Matrix<double, K, N> G;
  // de~ = L^-1 de.
  for (int a = 0; a < M; ++a) {
    Row r = Li(a, 0) * inn.e[0].v.transpose();
    for (int c = 1; c <= a; ++c) r += Li(a, c) * inn.e[c].v.transpose();
    G.row(a) = r;
  }
  // X = L^-1 dS; only X(a, d) with d <= a is needed below.
  Row X[M][M];
  for (int a = 0; a < M; ++a) {
    for (int d = 0; d <= a; ++d) {
      Row r = Li(a, 0) * inn.S(0, d).v.transpose();
      for (int c = 1; c <= a; ++c) r += Li(a, c) * inn.S(c, d).v.transpose();
      X[a][d] = r;
    }
  }
  // A = X L^-T = L^-1 dS L^-T; A(a, b) for b <= a.
  const double root_half = std::sqrt(0.5);
  auto A = [&](int a, int b) {
    Row r = Li(b, 0) * X[a][0];
    for (int d = 1; d <= b; ++d) r += Li(b, d) * X[a][d];
    return r;
  };
  int row = M;
  for (int a = 0; a < M; ++a) G.row(row++) = root_half * A(a, a);
  for (int a = 0; a < M; ++a) {
    for (int b = 0; b < a; ++b) G.row(row++) = A(a, b);
  }
  return G;
}

template <int N>
class FisherSink {
 public:
  template <int M>
  PEMCAL_FLATTEN void operator()(int /*k*/, const Innovation<ceres::Jet<double, N>, M>& inn) {
    constexpr int K = M + M * (M + 1) / 2;
    gram_.template NextRows<K>() = FisherRows<N, M>(inn);
  }
  /// Auxiliary likelihood terms (framework/prediction_error_cost.h) count the same way.
  template <int M>
  void Auxiliary(int k, const Innovation<ceres::Jet<double, N>, M>& inn) {
    (*this)(k, inn);
  }

  const Eigen::Matrix<double, N, N>& fisher() const { return gram_.sum(); }

 private:
  // 8 samples of a 3-axis measurement (9 rows each).
  BufferedGram<N, 72> gram_;
};

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_FISHER_SINK_H_
