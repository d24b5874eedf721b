// Accumulates the Fisher information from the innovations of a Jet pass.
//
// For each sample the derivative lanes of e_t and S_t (one lane per free
// parameter) are whitened with the Cholesky factor L of S_t:
//   de~ = L^-1 de,  dS~ = L^-1 dS L^-T,
// and stacked into G_t = [de~ ; sqrt(1/2) diag(dS~) ; strict lower(dS~)], so
// that G_t^T G_t = de^T S^-1 de + 1/2 tr(S^-1 dS_i S^-1 dS_j). The sum over t
// is the Fisher information (docs/theory.md section 5.1). O(1) memory.
//
// Speed: L^-1 is formed once per sample, and the whitening is a few M x M
// by M x N products over all lanes at once (one row per entry of e or S)
// instead of one lane at a time. The rows go to a window of
// framework/lockstep_gram.h, which folds many samples into the sum at once
// and joins the lanes of several passes.
#ifndef PEMCAL_FRAMEWORK_FISHER_SINK_H_
#define PEMCAL_FRAMEWORK_FISHER_SINK_H_

#include <cmath>

#include "framework/dual.h"

#include "framework/ekf.h"
#include "framework/lockstep_gram.h"

namespace pemcal {

/// Fills the rows of G_t for one innovation; returns the lane matrix.
template <int N, int M>
Eigen::Matrix<double, M + M*(M + 1) / 2, N> FisherRows(const Innovation<Dual<N>, M>& inn) {
  constexpr int K = M + M * (M + 1) / 2;
  // One row per entry, one column per lane; row-major, so that the products
  // run along the lanes (vectorised) rather than along the M entries.
  using Lanes = Eigen::Matrix<double, M, N, Eigen::RowMajor>;
  Mat<double, M, M> L;
  for (int a = 0; a < M; ++a) {
    for (int b = 0; b < M; ++b) L(a, b) = inn.L(a, b).a;
  }
  // L^-1, lower triangular (the entries above the diagonal come out 0).
  const Mat<double, M, M> Li = SolveLower<double, M, M>(L, Mat<double, M, M>::Identity());

  Eigen::Matrix<double, K, N> G;
  // de~ = L^-1 de: one M x M by M x N product over all lanes at once.
  Lanes E;
  for (int a = 0; a < M; ++a) E.row(a) = inn.e[a].v.transpose();
  G.template topRows<M>().noalias() = Li * E;
  // X_d = L^-1 dS(:, d), the d-th column of L^-1 dS, for every column d.
  Lanes X[M];
  for (int d = 0; d < M; ++d) {
    Lanes Sd;
    for (int c = 0; c < M; ++c) Sd.row(c) = inn.S(c, d).v.transpose();
    X[d].noalias() = Li * Sd;
  }
  // Row a of L^-1 dS L^-T = (L^-1 [X_0(a); X_1(a); ...])^T, of which the
  // entries b <= a are used (the matrix is symmetric).
  const double root_half = std::sqrt(0.5);
  int row = M;
  Lanes A[M];
  for (int a = 0; a < M; ++a) {
    Lanes Ya;
    for (int d = 0; d < M; ++d) Ya.row(d) = X[d].row(a);
    A[a].noalias() = Li * Ya;  // A[a].row(b) = (L^-1 dS L^-T)(a, b)
  }
  for (int a = 0; a < M; ++a) G.row(row++) = root_half * A[a].row(a);
  for (int a = 0; a < M; ++a) {
    for (int b = 0; b < a; ++b) G.row(row++) = A[a].row(b);
  }
  return G;
}

/// Writes the rows of every innovation of a pass, this pass's lanes only, to
/// a LockstepGram window (framework/lockstep_gram.h), which sums G_t^T G_t
/// over the lanes of every pass.
template <int N>
class FisherSink {
 public:
  explicit FisherSink(LockstepGram::Writer* out) : out_(out) {}

  template <int M>
  PEMCAL_FLATTEN void operator()(int /*k*/, const Innovation<Dual<N>, M>& inn) {
    Write(FisherRows<N, M>(inn), 1.0);
  }
  /// Auxiliary likelihood terms (framework/prediction_error_cost.h) count the same way.
  template <int M>
  void Auxiliary(int k, const Innovation<Dual<N>, M>& inn) {
    (*this)(k, inn);
  }

  /// The deviation terms of a held run (framework/held_runs.h): `count`
  /// innovations of covariance noise.S whose values do not depend on the
  /// parameters, so only the 1/2 tr(S^-1 dS_i S^-1 dS_j) rows, count times.
  template <int M>
  PEMCAL_FLATTEN void HeldScatter(int /*k*/, int count, const Innovation<Dual<N>, M>& noise) {
    Write(FisherRows<N, M>(noise), std::sqrt(static_cast<double>(count)));
  }

 private:
  template <int K>
  void Write(const Eigen::Matrix<double, K, N>& G, double scale) {
    double* out = out_->Next(K);
    for (int c = 0; c < out_->count(); ++c) {
      for (int r = 0; r < K; ++r) out[c * LockstepGram::Writer::stride() + r] = scale * G(r, c);
    }
  }

  LockstepGram::Writer* out_;
};

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_FISHER_SINK_H_
