// Held runs: repeated measurements of a state that does not move, entered
// through their sufficient statistics instead of one update each.
//
// Over a run of n samples where the state is held (the steps between them
// have dt = 0 and no process noise) and every sample has the same linear(ised)
// model y_i = h(x) + e_i, e_i ~ N(0, R), the joint density of y_1..y_n
// factors into the density of the mean y_bar ~ N(h(x), R / n) and that of
// the deviations d_i = y_i - y_bar, which does not involve x at all. The
// negative log-likelihood of the run (the constant (m n / 2) log 2 pi left
// out, as everywhere) is therefore
//
//   1/2 (e^T S^-1 e + log det S),  e = y_bar - h(x),  S = H P H^T + R / n
//   + 1/2 tr(R^-1 C) + (n - 1)/2 log det R + (m / 2) log n,
//
// C = sum_i d_i d_i^T the scatter, and the state after the run is the update
// with y_bar and R / n. For a linear model both the likelihood and the state
// are exactly those of n sequential updates (docs/theory.md section 2, "Held
// runs"). The EKF relinearises between sequential updates; to keep that, the
// filter updates the first few samples of a run one by one (EkfOptions::
// rest_batching_prefix) and batches the rest, whose corrections are then at
// the noise level and their second-order terms far below it.
//
// A sink takes batches when it has
//   void HeldScatter(int k, int count, const Innovation<T, M>& noise);
// the deviation terms of a run: `count` (= n - 1) independent innovations of
// covariance noise.S = R whose values carry no information on the parameters
// (noise.e = 0). The mean's innovation reaches the sink as an ordinary one.
// Sinks without HeldScatter (diagnostics that look at every sample) get the
// per-sample filter.
#ifndef PEMCAL_FRAMEWORK_HELD_RUNS_H_
#define PEMCAL_FRAMEWORK_HELD_RUNS_H_

#include <cmath>
#include <type_traits>
#include <utility>

#include "framework/eigen_types.h"
#include "framework/ekf.h"
#include "framework/scalar.h"
#include "framework/small_linear_algebra.h"

namespace pemcal {

/// Mean and scatter of M-vectors (double).
template <int M>
struct SampleMoments {
  int count = 0;
  Vec<double, M> mean = Vec<double, M>::Zero();
  Mat<double, M, M> scatter = Mat<double, M, M>::Zero();  ///< sum (y_i - mean)(y_i - mean)^T
};

/// Moments of y(i), i in [begin, end) (two passes: the scatter is formed
/// around the mean, so no cancellation).
template <int M, class Get>
SampleMoments<M> MomentsOf(int begin, int end, const Get& y) {
  SampleMoments<M> m;
  m.count = end - begin;
  if (m.count <= 0) return m;
  for (int i = begin; i < end; ++i) m.mean += y(i);
  m.mean /= static_cast<double>(m.count);
  for (int i = begin; i < end; ++i) {
    const Vec<double, M> d = y(i) - m.mean;
    m.scatter.noalias() += d * d.transpose();
  }
  return m;
}

/// The deviation terms of a run of m.count samples with noise R:
///   1/2 tr(R^-1 C) + (m.count - 1)/2 log det R + (M / 2) log m.count
/// added to *cost, and *noise set to the innovation HeldScatter receives
/// (e = 0, S = R). False when R is not positive definite or the sum is not
/// finite.
template <typename T, int M>
bool AddScatterTerm(const SampleMoments<M>& m,
                    const Mat<T, M, M>& R,
                    T* cost,
                    Innovation<T, M>* noise) {
  using std::log;
  noise->S = R;
  if (!CholeskyLower<T, M>(R, &noise->L)) return false;
  noise->e.setZero();
  noise->whitened.setZero();
  noise->mahalanobis2 = T(0);
  noise->log_det_S = T(0);
  for (int i = 0; i < M; ++i) noise->log_det_S += T(2.0) * log(noise->L(i, i));
  // tr(R^-1 C) = tr(L^-1 C L^-T), R = L L^T: two triangular solves.
  const Mat<T, M, M> X = SolveLower<T, M, M>(noise->L, m.scatter.template cast<T>());
  const Mat<T, M, M> Y = SolveLower<T, M, M>(noise->L, Mat<T, M, M>(X.transpose()));
  T trace = Y(0, 0);
  for (int i = 1; i < M; ++i) trace += Y(i, i);
  const T term = T(0.5) * trace + T(0.5 * (m.count - 1)) * noise->log_det_S +
                 T(0.5 * M * std::log(static_cast<double>(m.count)));
  if (!IsFiniteAll(term)) return false;
  *cost += term;
  return true;
}

namespace internal {
template <class Sink, typename T, int M, class = void>
struct TakesHeldBatches : std::false_type {};
template <class Sink, typename T, int M>
struct TakesHeldBatches<Sink,
                        T,
                        M,
                        std::void_t<decltype(std::declval<Sink&>().HeldScatter(
                            0, 0, std::declval<const Innovation<T, M>&>()))>> : std::true_type {};

template <class Def, class = void>
struct HasHeldRuns : std::false_type {};
template <class Def>
struct HasHeldRuns<Def, std::void_t<decltype(std::declval<const Def&>().HeldRunEnd(0))>>
    : std::true_type {};
}  // namespace internal

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_HELD_RUNS_H_
