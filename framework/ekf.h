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
//
// MeasurementModel concept (for the same State and T):
//   static constexpr int kMeasDim;      // m
//   // Predicted output y_hat(x) and H = d y_hat / d dx at dx = 0.
//   Vec<T, m> Predict(const State& x, Mat<T, m, n>* H) const;
//
// After Update the error state is reset to zero with a reset Jacobian of I
// (THEORY.md section 2): the gradient differentiates exactly this filter.
// Innovations are formed from the *predicted* state, before the update.
#ifndef PEMCAL_FRAMEWORK_EKF_H_
#define PEMCAL_FRAMEWORK_EKF_H_

#include <string>

#include "framework/eigen_types.h"
#include "framework/small_linear_algebra.h"

namespace pemcal {

/// How the covariance is updated after a measurement.
enum class CovarianceUpdate {
  kSymmetrized,  ///< P - K S K^T, then (P + P^T)/2. Cheapest.
  kJoseph,       ///< (I - K H) P (I - K H)^T + K R K^T. Keeps P PSD by construction.
};

struct EkfOptions {
  CovarianceUpdate covariance_update = CovarianceUpdate::kSymmetrized;
};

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

template <class ProcessModel>
class ErrorStateEkf {
 public:
  using T = typename ProcessModel::Scalar;
  using State = typename ProcessModel::State;
  static constexpr int kN = ProcessModel::kTangentDim;
  using Cov = Mat<T, kN, kN>;

  ErrorStateEkf(const ProcessModel& process, const EkfOptions& options)
      : process_(process), options_(options) {}

  void Reset(const State& x0, const Cov& P0) {
    x_ = x0;
    P_ = P0;
  }

  /// Time update over dt seconds with input u (e.g. the gyroscope sample).
  void Predict(const Vec<double, ProcessModel::kInputDim>& u, double dt) {
    Cov F, Q;
    x_ = process_.Propagate(x_, u, dt, &F, &Q);
    P_ = F * P_ * F.transpose() + Q;
  }

  /// Measurement update with y and noise covariance R. Returns false (state
  /// untouched) when S is not positive definite or is not finite.
  template <class MeasurementModel>
  bool Update(const MeasurementModel& model, const Vec<double, MeasurementModel::kMeasDim>& y,
              const Mat<T, MeasurementModel::kMeasDim, MeasurementModel::kMeasDim>& R,
              Innovation<T, MeasurementModel::kMeasDim>* out) {
    constexpr int M = MeasurementModel::kMeasDim;
    using std::log;
    Mat<T, M, kN> H;
    const Vec<T, M> y_hat = model.Predict(x_, &H);
    Innovation<T, M>& inn = *out;
    inn.e = y.template cast<T>() - y_hat;
    const Mat<T, kN, M> PHt = P_ * H.transpose();
    inn.S = H * PHt + R;
    if (!CholeskyLower<T, M>(inn.S, &inn.L)) return false;
    inn.whitened = SolveLower<T, M, 1>(inn.L, inn.e);
    inn.mahalanobis2 = inn.whitened.squaredNorm();
    inn.log_det_S = T(0);
    for (int i = 0; i < M; ++i) inn.log_det_S += T(2.0) * log(inn.L(i, i));
    if (!IsFiniteAll(inn.mahalanobis2) || !IsFiniteAll(inn.log_det_S)) return false;

    // K = P H^T S^-1 = (S^-1 H P)^T, from the Cholesky factor.
    const Mat<T, M, kN> SinvHP =
        SolveLowerTransposed<T, M, kN>(inn.L, SolveLower<T, M, kN>(inn.L, PHt.transpose()));
    const Mat<T, kN, M> K = SinvHP.transpose();
    const Vec<T, kN> dx = K * inn.e;
    x_ = process_.Retract(x_, dx);
    if (options_.covariance_update == CovarianceUpdate::kJoseph) {
      const Cov I_KH = Cov::Identity() - K * H;
      P_ = I_KH * P_ * I_KH.transpose() + K * R * K.transpose();
    } else {
      P_ -= K * PHt.transpose();  // K S K^T == K H P
      P_ = T(0.5) * (P_ + P_.transpose()).eval();
    }
    return true;
  }

  const State& state() const { return x_; }
  const Cov& covariance() const { return P_; }

 private:
  const ProcessModel& process_;
  EkfOptions options_;
  State x_;
  Cov P_;
};

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_EKF_H_
