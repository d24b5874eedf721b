// The rest likelihood of a gyroscope (docs/theory.md section 5.3): on samples
// at rest the body does not turn, so each sample there is y_g = b_g + v,
// v ~ N(0, Sigma_g), and adds
//   1/2 (r^T Sigma_g^-1 r + log det Sigma_g),  r = y_g - b_g  (rad/s),
// to the negative log-likelihood. These terms carry what a two-stage
// procedure takes from the rests (b_g, Sigma_g) inside the one likelihood;
// a filter that uses them holds the attitude over the same rests, so each
// sample is used once. Templated on the scalar T; each term reaches the
// sink's Auxiliary(k, innovation) with S = Sigma_g.
#ifndef PEMCAL_MODELS_IMU_REST_LIKELIHOOD_H_
#define PEMCAL_MODELS_IMU_REST_LIKELIHOOD_H_

#include <cmath>
#include <vector>

#include "framework/eigen_types.h"
#include "framework/ekf.h"
#include "framework/held_runs.h"
#include "framework/scalar.h"
#include "framework/sequence.h"
#include "framework/small_linear_algebra.h"

namespace pemcal {
namespace imu {

/// Adds the terms of every sample of `rests` to *cost; `chol` is the lower
/// Cholesky factor of `cov`. False when the sum is not finite. With
/// `batched` and a sink that takes batches (framework/held_runs.h), each rest
/// enters as its mean, y_mean - b_g with S = Sigma_g / n, and its scatter:
/// the same sum (the terms are linear-Gaussian in b_g), in one update a rest.
template <typename T, class Sink>
bool GyroRestLikelihood(const Sequence& seq,
                        const std::vector<SampleRange>& rests,
                        const Vec3<T>& bias,
                        const Mat3<T>& cov,
                        const Mat3<T>& chol,
                        bool batched,
                        T* cost,
                        Sink& sink) {
  using std::log;
  Innovation<T, 3> inn;
  inn.S = cov;
  inn.L = chol;
  inn.log_det_S = T(2.0) * (log(inn.L(0, 0)) + log(inn.L(1, 1)) + log(inn.L(2, 2)));
  T sum = T(0);
  for (const SampleRange& r : rests) {
    if constexpr (internal::TakesHeldBatches<Sink, T, 3>::value) {
      if (batched && r.end - r.begin >= 2) {
        const SampleMoments<3> m = MomentsOf<3>(r.begin, r.end, [&](int k) { return seq.gyro[k]; });
        const double n = static_cast<double>(m.count);
        Innovation<T, 3> mean;
        mean.e = m.mean.template cast<T>() - bias;
        mean.S = cov * T(1.0 / n);
        mean.L = chol * T(1.0 / std::sqrt(n));
        mean.whitened = SolveLower<T, 3, 1>(mean.L, mean.e);
        mean.mahalanobis2 = mean.whitened.squaredNorm();
        mean.log_det_S = inn.log_det_S - T(3.0 * std::log(n));
        sum += T(0.5) * (mean.mahalanobis2 + mean.log_det_S);
        sink.Auxiliary(r.begin, mean);
        Innovation<T, 3> noise;
        if (!AddScatterTerm<T, 3>(m, cov, &sum, &noise)) return false;
        sink.HeldScatter(r.begin, m.count - 1, noise);
        continue;
      }
    }
    for (int k = r.begin; k < r.end; ++k) {
      inn.e = seq.gyro[k].template cast<T>() - bias;
      inn.whitened = SolveLower<T, 3, 1>(inn.L, inn.e);
      inn.mahalanobis2 = inn.whitened.squaredNorm();
      sum += T(0.5) * (inn.mahalanobis2 + inn.log_det_S);
      sink.Auxiliary(k, inn);
    }
  }
  *cost += sum;
  return IsFiniteAll(sum);
}

}  // namespace imu
}  // namespace pemcal

#endif  // PEMCAL_MODELS_IMU_REST_LIKELIHOOD_H_
