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

#include "framework/ekf.h"
#include "framework/eigen_types.h"
#include "framework/scalar.h"
#include "framework/sequence.h"
#include "framework/small_linear_algebra.h"

namespace pemcal {
namespace imu {

/// Adds the terms of every sample of `rests` to *cost; `chol` is the lower
/// Cholesky factor of `cov`. False when the sum is not finite.
template <typename T, class Sink>
bool GyroRestLikelihood(const Sequence& seq, const std::vector<SampleRange>& rests,
                        const Vec3<T>& bias, const Mat3<T>& cov, const Mat3<T>& chol, T* cost,
                        Sink& sink) {
  using std::log;
  Innovation<T, 3> inn;
  inn.S = cov;
  inn.L = chol;
  inn.log_det_S = T(2.0) * (log(inn.L(0, 0)) + log(inn.L(1, 1)) + log(inn.L(2, 2)));
  T sum = T(0);
  for (const SampleRange& r : rests) {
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
