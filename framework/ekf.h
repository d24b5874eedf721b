// One generic error-state (multiplicative) Extended Kalman Filter.
//
// The filter is a template on a process model and, per update, on a
// measurement model; both are templates on the scalar T, so that
// ceres::Jet can differentiate the whole filter with respect to the model
// parameters. Nothing here knows about sensors.
//
// ProcessModel concept (T = ProcessModel::Scalar):
//   static constexpr int kTangentDim;   // n, dimension of the error state
//   static constexpr int kInputDim;     // size of the input u_t
//   using State = ...;                  // nominal state (e.g. Quat<T>)
//   // x_{t+1} = f(x_t, u_t), its error-state Jacobian F and the process
//   // noise covariance Q (n x n), both in the error-state coordinates.
//   State Propagate(const State& x, const Vec<double, kInputDim>& u, double dt,
//                   Mat<T, n, n>* F, Mat<T, n, n>* Q) const;
//   // x (+) dx: applies an error-state correction to the nominal state.
//   State Retract(const State& x, const Vec<T, n>& dx) const;
//   // Optional: true when F is always the identity; the filter then skips
//   // F P F^T (which would return P bit for bit).
//   static constexpr bool kIdentityTransition = true;
//   // Optional: true when a step of dt = 0 leaves the state as it is with
//   // Q = 0 (F = I); the filter then skips such steps (a model that holds its
//   // state over rests runs them at dt = 0: most of a calibration log).
//   static constexpr bool kHoldsAtZeroPeriod = true;
//
// MeasurementModel concept (for the same State and T):
//   static constexpr int kMeasDim;      // m
//   // Predicted output y_hat(x) and H = d y_hat / d dx at dx = 0.
//   Vec<T, m> Predict(const State& x, Mat<T, m, n>* H) const;
//   // Optional: H is exactly zero outside its first c columns (c <= n), for
//   // every state; the filter then skips the products with those zeros.
//   static constexpr int kJacobianColumns = c;
//
// After Update the error state is reset to zero with a reset Jacobian of I
// (docs/theory.md section 2): the gradient differentiates exactly this filter.
// Innovations are formed from the *predicted* state, before the update.
//
// Speed: with T = Dual<N> every scalar operation is a small vector loop;
// Update and Predict are flattened (every call inlined into them) for the
// widths that calibrations use, each with an AVX2 twin chosen at run time
// (framework/simd.h: the same bits, half the instructions), and P is kept
// exactly symmetric so that only its lower triangle is computed.
#ifndef PEMCAL_FRAMEWORK_EKF_H_
#define PEMCAL_FRAMEWORK_EKF_H_

#include <string>
#include <type_traits>

#include "framework/eigen_types.h"
#include "framework/scalar.h"
#include "framework/simd.h"
#include "framework/small_linear_algebra.h"

// Inlines every call made by the function it marks. Without it GCC leaves
// most Jet operations as out-of-line calls, which cost more than the
// arithmetic they do.
#if defined(__GNUC__) || defined(__clang__)
#define PEMCAL_FLATTEN __attribute__((flatten))
#else
#define PEMCAL_FLATTEN
#endif
// Keeps a call a call, also inside a flattened function: the measurement
// inputs of a sample are flattened into their caller (prediction_error_cost.h)
// without a third copy of the update.
#if defined(__GNUC__) || defined(__clang__)
#define PEMCAL_NOINLINE __attribute__((noinline))
#else
#define PEMCAL_NOINLINE
#endif

namespace pemcal {

/// How the covariance is updated after a measurement.
enum class CovarianceUpdate {
  kSymmetrized,  ///< P - K S K^T, kept exactly symmetric. Cheapest.
  kJoseph,       ///< (I - K H) P (I - K H)^T + K R K^T. Keeps P PSD by construction.
};

struct EkfOptions {
  CovarianceUpdate covariance_update = CovarianceUpdate::kSymmetrized;
  /// Held runs (samples at rest, the state held between them) enter the
  /// cost and Fisher passes through their mean and scatter
  /// (framework/held_runs.h) after the first rest_batching_prefix samples of
  /// each run, which are updated one by one so that the filter has
  /// relinearised to the noise level. Off: one update per sample.
  bool rest_batching = true;
  int rest_batching_prefix = 64;
};

class ConfigNode;
/// Reads an `ekf` section (covariance_update: symmetrized | joseph;
/// rest_batching: true | false; rest_batching_prefix: samples >= 1).
EkfOptions ParseEkfOptions(const ConfigNode& ekf);

/// One innovation of an M-dimensional measurement: e = y - y_hat from the
/// predicted state, S = H P H^T + R and quantities derived from its Cholesky
/// factor L (S = L L^T).
template <typename T, int M>
struct Innovation {
  Vec<T, M> e;
  Mat<T, M, M> S;
  Mat<T, M, M> L;
  Vec<T, M> whitened;  ///< L^-1 e; its squared norm is e^T S^-1 e.
  T mahalanobis2;      ///< e^T S^-1 e (the normalised innovation squared, NIS)
  T log_det_S;         ///< log det S = 2 sum log L_ii
};

namespace ekf_internal {

template <class Process, class = void>
struct IdentityTransition : std::false_type {};
template <class Process>
struct IdentityTransition<Process, std::void_t<decltype(Process::kIdentityTransition)>>
    : std::bool_constant<Process::kIdentityTransition> {};

template <class Process, class = void>
struct HoldsAtZeroPeriod : std::false_type {};
template <class Process>
struct HoldsAtZeroPeriod<Process, std::void_t<decltype(Process::kHoldsAtZeroPeriod)>>
    : std::bool_constant<Process::kHoldsAtZeroPeriod> {};

template <class Measurement, int N, class = void>
struct JacobianColumns {
  static constexpr int value = N;
};
template <class Measurement, int N>
struct JacobianColumns<Measurement, N, std::void_t<decltype(Measurement::kJacobianColumns)>> {
  static_assert(Measurement::kJacobianColumns >= 0 && Measurement::kJacobianColumns <= N,
                "kJacobianColumns must lie in [0, kTangentDim]");
  static constexpr int value = Measurement::kJacobianColumns;
};

// Flattening every width would multiply compile time for widths no
// calibration uses; the others keep ordinary inlining. The baseline code is
// flattened up to the 16 lanes a pass carries without AVX2, the AVX2 twin up
// to 36 (simd::MaxLanesPerPass); double (no lanes) has no twin: it has
// nothing to vectorise.
template <typename T>
inline constexpr bool kFlatten = JetTraits<T>::kLanes <= 16;
template <typename T>
inline constexpr bool kFlattenAvx2 =
    PEMCAL_HAVE_AVX2_TWIN&& JetTraits<T>::kLanes >= 1 && JetTraits<T>::kLanes <= 36;

}  // namespace ekf_internal

template <class ProcessModel>
class ErrorStateEkf {
 public:
  using Process = ProcessModel;
  using T = typename ProcessModel::Scalar;
  using State = typename ProcessModel::State;
  static constexpr int kN = ProcessModel::kTangentDim;
  using Cov = Mat<T, kN, kN>;

  /// The filter refers to `process` (it is large for Jet scalars and
  /// outlives the filter in every use): it must stay alive as long as the
  /// filter. A temporary would dangle, so that overload is deleted.
  ErrorStateEkf(const ProcessModel& process, const EkfOptions& options)
      : process_(process), options_(options) {}
  ErrorStateEkf(ProcessModel&& process, const EkfOptions& options) = delete;

  void Reset(const State& x0, const Cov& P0) {
    x_ = x0;
    P_ = P0;
  }

  /// Time update over dt seconds with input u (e.g. the gyroscope sample).
  PEMCAL_NOINLINE void Predict(const Vec<double, ProcessModel::kInputDim>& u, double dt) {
    if constexpr (ekf_internal::HoldsAtZeroPeriod<ProcessModel>::value) {
      if (dt == 0.0) return;
    }
    if constexpr (ekf_internal::kFlattenAvx2<T>) {
      if (simd::Avx2Enabled()) return PredictAvx2(u, dt);
    }
    if constexpr (ekf_internal::kFlatten<T>) {
      PredictFlat(u, dt);
    } else {
      PredictImpl(u, dt);
    }
  }

  /// Measurement update with y and noise covariance R. Returns false (state
  /// untouched) when S is not positive definite or is not finite.
  template <class MeasurementModel>
  PEMCAL_NOINLINE bool Update(
      const MeasurementModel& model,
      const Vec<double, MeasurementModel::kMeasDim>& y,
      const Mat<T, MeasurementModel::kMeasDim, MeasurementModel::kMeasDim>& R,
      Innovation<T, MeasurementModel::kMeasDim>* out) {
    if constexpr (ekf_internal::kFlattenAvx2<T>) {
      if (simd::Avx2Enabled()) return UpdateAvx2(model, y, R, out);
    }
    if constexpr (ekf_internal::kFlatten<T>) {
      return UpdateFlat(model, y, R, out);
    } else {
      return UpdateImpl(model, y, R, out);
    }
  }

  /// P += Q: process noise the process model does not know of (the
  /// definition's ExtraProcessNoise, framework/prediction_error_cost.h).
  void AddProcessNoise(const Cov& Q) { P_ += Q; }

  const State& state() const { return x_; }
  const Cov& covariance() const { return P_; }

 private:
  PEMCAL_FLATTEN void PredictFlat(const Vec<double, ProcessModel::kInputDim>& u, double dt) {
    PredictImpl(u, dt);
  }

  template <class MeasurementModel>
  PEMCAL_FLATTEN bool UpdateFlat(
      const MeasurementModel& model,
      const Vec<double, MeasurementModel::kMeasDim>& y,
      const Mat<T, MeasurementModel::kMeasDim, MeasurementModel::kMeasDim>& R,
      Innovation<T, MeasurementModel::kMeasDim>* out) {
    return UpdateImpl(model, y, R, out);
  }

  // The AVX2 twins: the same source, compiled for AVX2 (framework/simd.h).
  PEMCAL_FLATTEN_AVX2 void PredictAvx2(const Vec<double, ProcessModel::kInputDim>& u, double dt) {
    PredictImpl(u, dt);
  }
  template <class MeasurementModel>
  PEMCAL_FLATTEN_AVX2 bool UpdateAvx2(
      const MeasurementModel& model,
      const Vec<double, MeasurementModel::kMeasDim>& y,
      const Mat<T, MeasurementModel::kMeasDim, MeasurementModel::kMeasDim>& R,
      Innovation<T, MeasurementModel::kMeasDim>* out) {
    return UpdateImpl(model, y, R, out);
  }

  void PredictImpl(const Vec<double, ProcessModel::kInputDim>& u, double dt) {
    Cov F, Q;
    x_ = process_.Propagate(x_, u, dt, &F, &Q);
    if constexpr (ekf_internal::IdentityTransition<ProcessModel>::value) {
      P_ += Q;
    } else {
      P_ = F * P_ * F.transpose() + Q;
    }
  }

  template <class MeasurementModel>
  bool UpdateImpl(const MeasurementModel& model,
                  const Vec<double, MeasurementModel::kMeasDim>& y,
                  const Mat<T, MeasurementModel::kMeasDim, MeasurementModel::kMeasDim>& R,
                  Innovation<T, MeasurementModel::kMeasDim>* out) {
    constexpr int M = MeasurementModel::kMeasDim;
    constexpr int C = ekf_internal::JacobianColumns<MeasurementModel, kN>::value;
    using std::log;
    Mat<T, M, kN> H;
    const Vec<T, M> y_hat = model.Predict(x_, &H);
    Innovation<T, M>& inn = *out;
    for (int i = 0; i < M; ++i) inn.e[i] = y[i] - y_hat[i];

    // P H^T and S = H P H^T + R, reading only the columns of H that can be
    // nonzero. S is symmetric: its lower triangle, mirrored.
    Mat<T, kN, M> PHt;
    for (int i = 0; i < kN; ++i) {
      for (int j = 0; j < M; ++j) {
        PHt(i, j) = SumOfProducts<C>([&](int k) { return P_(i, k) * H(j, k); });
      }
    }
    for (int j = 0; j < M; ++j) {
      for (int i = j; i < M; ++i) {
        inn.S(i, j) = SumOfProducts<C>([&](int k) { return H(i, k) * PHt(k, j); }) + R(i, j);
        if (i != j) inn.S(j, i) = inn.S(i, j);
      }
    }
    if (!CholeskyLower<T, M>(inn.S, &inn.L)) return false;
    inn.whitened = SolveLower<T, M, 1>(inn.L, inn.e);
    inn.mahalanobis2 = inn.whitened.squaredNorm();
    inn.log_det_S = T(0);
    for (int i = 0; i < M; ++i) inn.log_det_S += 2.0 * log(inn.L(i, i));
    if (!IsFiniteAll(inn.mahalanobis2) || !IsFiniteAll(inn.log_det_S)) return false;

    // W = L^-1 H P. Then K = P H^T S^-1 = W^T L^-1, so that
    //   dx = K e = W^T (L^-1 e)   and   K S K^T = K H P = W^T W.
    const Mat<T, M, kN> W = SolveLower<T, M, kN>(inn.L, PHt.transpose());
    if (options_.covariance_update == CovarianceUpdate::kJoseph) {
      const Mat<T, kN, M> K = SolveLowerTransposed<T, M, kN>(inn.L, W).transpose();
      const Vec<T, kN> dx = K * inn.e;
      x_ = process_.Retract(x_, dx);
      const Cov I_KH = Cov::Identity() - K * H;
      P_ = I_KH * P_ * I_KH.transpose() + K * R * K.transpose();
      return true;
    }
    Vec<T, kN> dx;
    for (int i = 0; i < kN; ++i) {
      T s = W(0, i) * inn.whitened[0];
      for (int a = 1; a < M; ++a) s += W(a, i) * inn.whitened[a];
      dx[i] = s;
    }
    x_ = process_.Retract(x_, dx);
    // P - W^T W, lower triangle mirrored: P stays exactly symmetric.
    for (int j = 0; j < kN; ++j) {
      for (int i = j; i < kN; ++i) {
        T s = W(0, i) * W(0, j);
        for (int a = 1; a < M; ++a) s += W(a, i) * W(a, j);
        P_(i, j) -= s;
        if (i != j) P_(j, i) = P_(i, j);
      }
    }
    return true;
  }

  // term(0) + term(1) + ... + term(C - 1), grouped as t0 + (t1 + t2 + ...):
  // for three terms the order of Eigen's unrolled coefficient products.
  template <int C, class Term>
  static T SumOfProducts(const Term& term) {
    if constexpr (C == 0) {
      return T(0);
    } else if constexpr (C == 1) {
      return term(0);
    } else {
      T rest = term(1);
      for (int k = 2; k < C; ++k) rest += term(k);
      return term(0) + rest;
    }
  }

  const ProcessModel& process_;
  EkfOptions options_;
  State x_;
  Cov P_;
};

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_EKF_H_
