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
// by M x N products over all lanes at once (one row per entry of e or S),
// written as loops along the lanes so that the AVX2 twin (framework/simd.h)
// vectorises them four lanes wide; both compute the same bits. The rows go
// to a window of framework/lockstep_gram.h, which folds many samples into
// the sum at once and joins the lanes of several passes.
#ifndef PEMCAL_FRAMEWORK_FISHER_SINK_H_
#define PEMCAL_FRAMEWORK_FISHER_SINK_H_

#include <cmath>

#include "framework/dual.h"
#include "framework/ekf.h"
#include "framework/lockstep_gram.h"
#include "framework/simd.h"

namespace pemcal {

/// The rows of G_t for one innovation: K = M + M (M + 1) / 2 rows of N lanes.
template <int N, int M>
using FisherRowBlock = Eigen::Matrix<double, M + M*(M + 1) / 2, N, Eigen::RowMajor>;

/// Fills the rows of G_t for one innovation, each multiplied by `scale`.
/// Every loop runs along the lanes (the innermost index j), so that it
/// vectorises; L^-1 is lower triangular and only its lower part is read.
template <int N, int M>
PEMCAL_ALWAYS_INLINE void FillFisherRows(const Innovation<Dual<N>, M>& inn,
                                         double scale,
                                         FisherRowBlock<N, M>* G) {
  Mat<double, M, M> L;
  for (int a = 0; a < M; ++a) {
    for (int b = 0; b < M; ++b) L(a, b) = inn.L(a, b).a;
  }
  // L^-1, lower triangular (the entries above the diagonal come out 0).
  const Mat<double, M, M> Li = SolveLower<double, M, M>(L, Mat<double, M, M>::Identity());
  // out[j] = sum_{c <= a} Li(a, c) in[c][j]: row a of L^-1 times a lane matrix.
  auto whiten_row = [&](int a, const double* const* in, double* out) {
    for (int j = 0; j < N; ++j) out[j] = Li(a, 0) * in[0][j];
    for (int c = 1; c <= a; ++c) {
      const double w = Li(a, c);
      for (int j = 0; j < N; ++j) out[j] += w * in[c][j];
    }
  };
  // de~ = L^-1 de.
  const double* e_lanes[M];
  for (int a = 0; a < M; ++a) e_lanes[a] = inn.e[a].v.data();
  double* g = G->data();
  for (int a = 0; a < M; ++a) whiten_row(a, e_lanes, g + a * N);
  // X[d](a) = (L^-1 dS)(a, d), from column d of dS.
  double X[M][M][N];
  for (int d = 0; d < M; ++d) {
    const double* column[M];
    for (int c = 0; c < M; ++c) column[c] = inn.S(c, d).v.data();
    for (int a = 0; a < M; ++a) whiten_row(a, column, X[d][a]);
  }
  // (L^-1 dS L^-T)(a, b) = sum_{d <= b} Li(b, d) X[d](a), for b <= a (the
  // matrix is symmetric): the diagonal times sqrt(1/2), then the strict
  // lower triangle, row by row.
  const double root_half = std::sqrt(0.5);
  int row = M;
  double A[N];
  for (int a = 0; a < M; ++a) {
    const double* xa[M];
    for (int d = 0; d < M; ++d) xa[d] = X[d][a];
    whiten_row(a, xa, A);
    for (int j = 0; j < N; ++j) g[row * N + j] = root_half * A[j];
    ++row;
  }
  for (int a = 1; a < M; ++a) {
    const double* xa[M];
    for (int d = 0; d < M; ++d) xa[d] = X[d][a];
    for (int b = 0; b < a; ++b) whiten_row(b, xa, g + (row++) * N);
  }
  if (scale != 1.0) {
    for (int i = 0; i < G->size(); ++i) g[i] *= scale;
  }
}

/// The rows of G_t for one innovation (G_t^T G_t is the sample's Fisher
/// information).
template <int N, int M>
FisherRowBlock<N, M> FisherRows(const Innovation<Dual<N>, M>& inn) {
  FisherRowBlock<N, M> G;
  FillFisherRows<N, M>(inn, 1.0, &G);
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
  void operator()(int /*k*/, const Innovation<Dual<N>, M>& inn) {
    Write(inn, 1.0);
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
  void HeldScatter(int /*k*/, int count, const Innovation<Dual<N>, M>& noise) {
    Write(noise, std::sqrt(static_cast<double>(count)));
  }

 private:
  template <int M>
  void Write(const Innovation<Dual<N>, M>& inn, double scale) {
    if constexpr (PEMCAL_HAVE_AVX2_TWIN) {
      if (simd::Avx2Enabled()) return WriteAvx2(inn, scale);
    }
    WriteFlat(inn, scale);
  }
  template <int M>
  PEMCAL_FLATTEN void WriteFlat(const Innovation<Dual<N>, M>& inn, double scale) {
    WriteImpl(inn, scale);
  }
  template <int M>
  PEMCAL_FLATTEN_AVX2 void WriteAvx2(const Innovation<Dual<N>, M>& inn, double scale) {
    WriteImpl(inn, scale);
  }
  template <int M>
  PEMCAL_ALWAYS_INLINE void WriteImpl(const Innovation<Dual<N>, M>& inn, double scale) {
    constexpr int K = M + M * (M + 1) / 2;
    FisherRowBlock<N, M> G;
    FillFisherRows<N, M>(inn, scale, &G);
    double* out = out_->Next(K);
    const int stride = out_->stride(), count = out_->count();
    for (int r = 0; r < K; ++r) {
      for (int c = 0; c < count; ++c) out[r * stride + c] = G(r, c);
    }
  }

  LockstepGram::Writer* out_;
};

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_FISHER_SINK_H_
