// The filtered attitude of every sample of an IMU model's filter at theta:
// q_nb after all updates of the sample (Hamilton, scalar first) and the
// covariance P of its error (navigation-frame rotation vector, rad^2), from
// one pass of the model's PredictionErrorCost with a state sink
// (framework/prediction_error_cost.h). The navigation frame is the model's:
// z up; x along the horizontal field with a magnetometer, else the yaw gauge
// of the first sample.
#ifndef PEMCAL_MODELS_IMU_ATTITUDE_TRACE_H_
#define PEMCAL_MODELS_IMU_ATTITUDE_TRACE_H_

#include <vector>

#include <Eigen/Core>

#include "framework/ekf.h"
#include "framework/model_plugin.h"
#include "framework/rotation.h"

namespace pemcal {
namespace imu {

namespace internal {
struct AttitudeSink {
  std::vector<AttitudeSample>* out;
  template <int M>
  void operator()(int, const Innovation<double, M>&) {}
  template <int M>
  void Auxiliary(int, const Innovation<double, M>&) {}
  void State(int k, const Quat<double>& q, const Mat3<double>& P) {
    (*out)[k].q = Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z());
    (*out)[k].covariance = P;
  }
};
}  // namespace internal

/// One entry per sample of the log (`samples`, times `t`); entries of
/// samples no part covers stay the identity with zero covariance. False
/// when the filter cannot be run at theta.
template <class Cost>
bool FilteredAttitudes(const Cost& cost, const Eigen::VectorXd& theta, const std::vector<double>& t,
                       std::vector<AttitudeSample>* out) {
  out->assign(t.size(), AttitudeSample{});
  for (std::size_t k = 0; k < t.size(); ++k) (*out)[k].t = t[k];
  internal::AttitudeSink sink{out};
  double v = 0.0;
  return cost.Evaluate(theta.data(), &v, sink);
}

}  // namespace imu
}  // namespace pemcal

#endif  // PEMCAL_MODELS_IMU_ATTITUDE_TRACE_H_
