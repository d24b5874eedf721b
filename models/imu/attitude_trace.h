// The filtered attitude of every sample of an IMU model's filter at theta:
// q_nb after all updates of the sample (Hamilton, scalar first) and the
// covariance P of its error (navigation-frame rotation vector, rad^2), from
// one pass of the model's PredictionErrorCost with a state sink
// (framework/prediction_error_cost.h). The navigation frame is the model's:
// z up; x along the horizontal field with a magnetometer, else the yaw gauge
// of the first sample.
//
// SmoothedAttitudes: the same pass, then the Rauch-Tung-Striebel backward
// pass over each part. The process has F = I on the left deviation
// (models/imu/gyro_integration.h), so with the filtered (q_f, P_f) and
// predicted (q_p, P_p) attitudes of each sample:
//   C_k   = P_f,k P_p,k+1^-1
//   d     = Log(q_s,k+1 (.) q_p,k+1^-1)        (a navigation-frame rotation)
//   q_s,k = Exp(C_k d) (.) q_f,k
//   P_s,k = P_f,k + C_k (P_s,k+1 - P_p,k+1) C_k^T
// from q_s = q_f, P_s = P_f at the part's last sample. The smoothed
// attitude uses the whole log (not causal); the filtered one is causal.
// A cost whose state carries the body's acceleration (MotionState,
// body_motion.h) is smoothed over its 6-dim state with its own F instead
// (motion_smoother.h); SmoothedAttitudes and AttitudeTrace choose.
#ifndef PEMCAL_MODELS_IMU_ATTITUDE_TRACE_H_
#define PEMCAL_MODELS_IMU_ATTITUDE_TRACE_H_

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <vector>

#include "framework/ekf.h"
#include "framework/model_plugin.h"
#include "framework/rotation.h"
#include "models/imu/body_motion.h"
#include "models/imu/motion_smoother.h"

namespace pemcal {
namespace imu {

namespace trace_internal {
struct AttitudeSink {
  std::vector<AttitudeSample>* out;
  /// The predicted attitude of each sample, when the smoother needs it
  /// (nullptr: not recorded); has_predicted[k]: sample k was predicted
  /// from k - 1 (false at the start of a part).
  std::vector<AttitudeSample>* predicted = nullptr;
  std::vector<char>* has_predicted = nullptr;
  template <int M>
  void operator()(int, const Innovation<double, M>&) {}
  template <int M>
  void Auxiliary(int, const Innovation<double, M>&) {}
  void State(int k, const Quat<double>& q, const Mat3<double>& P) {
    (*out)[k].q = Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z());
    (*out)[k].covariance = P;
  }
  /// With body-motion states (body_motion.h): the attitude and its block of P.
  void State(int k, const MotionState<double>& x, const Mat<double, 6, 6>& P) {
    State(k, x.q, P.topLeftCorner<3, 3>());
  }
  void Predicted(int k, const Quat<double>& q, const Mat3<double>& P) {
    if (predicted == nullptr) return;
    (*predicted)[k].q = Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z());
    (*predicted)[k].covariance = P;
    (*has_predicted)[k] = 1;
  }
};

/// The backward pass of the file comment, in place on the filtered *out.
void SmoothAttitudes(const std::vector<AttitudeSample>& predicted,
                     const std::vector<char>& has_predicted,
                     std::vector<AttitudeSample>* out);
}  // namespace trace_internal

/// One entry per sample of the log (`samples`, times `t`); entries of
/// samples no part covers stay the identity with zero covariance. False
/// when the filter cannot be run at theta.
template <class Cost>
bool FilteredAttitudes(const Cost& cost,
                       const Eigen::VectorXd& theta,
                       const std::vector<double>& t,
                       std::vector<AttitudeSample>* out) {
  out->assign(t.size(), AttitudeSample{});
  for (std::size_t k = 0; k < t.size(); ++k) (*out)[k].t = t[k];
  trace_internal::AttitudeSink sink{out};
  double v = 0.0;
  return cost.Evaluate(theta.data(), &v, sink);
}

/// The RTS-smoothed attitude (file comment), one entry per sample as
/// FilteredAttitudes; over the 6-dim state for a MotionState cost. False
/// when the filter cannot be run at theta.
template <class Cost>
bool SmoothedAttitudes(const Cost& cost,
                       const Eigen::VectorXd& theta,
                       const std::vector<double>& t,
                       std::vector<AttitudeSample>* out) {
  if constexpr (kHasMotionState<Cost>) {
    return SmoothedMotionAttitudes(cost, theta, t, out);
  } else {
    out->assign(t.size(), AttitudeSample{});
    for (std::size_t k = 0; k < t.size(); ++k) (*out)[k].t = t[k];
    std::vector<AttitudeSample> predicted(t.size());
    std::vector<char> has_predicted(t.size(), 0);
    trace_internal::AttitudeSink sink{out, &predicted, &has_predicted};
    double v = 0.0;
    if (!cost.Evaluate(theta.data(), &v, sink)) return false;
    trace_internal::SmoothAttitudes(predicted, has_predicted, out);
    return true;
  }
}

/// FilteredAttitudes or SmoothedAttitudes.
template <class Cost>
bool AttitudeTrace(const Cost& cost,
                   const Eigen::VectorXd& theta,
                   AttitudeEstimate estimate,
                   const std::vector<double>& t,
                   std::vector<AttitudeSample>* out) {
  return estimate == AttitudeEstimate::kSmoothed ? SmoothedAttitudes(cost, theta, t, out)
                                                 : FilteredAttitudes(cost, theta, t, out);
}

}  // namespace imu
}  // namespace pemcal

#endif  // PEMCAL_MODELS_IMU_ATTITUDE_TRACE_H_
