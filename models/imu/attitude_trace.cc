#include "models/imu/attitude_trace.h"

namespace pemcal {
namespace imu {
namespace trace_internal {

void SmoothAttitudes(const std::vector<AttitudeSample>& predicted,
                     const std::vector<char>& has_predicted,
                     std::vector<AttitudeSample>* out) {
  // Backward from the last sample; a sample that was not predicted from its
  // predecessor starts a part, so the chain stops there and the previous
  // part's last sample keeps its filtered value.
  for (int k = static_cast<int>(out->size()) - 2; k >= 0; --k) {
    if (!has_predicted[k + 1]) continue;
    AttitudeSample& s = (*out)[k];
    const AttitudeSample& next = (*out)[k + 1];
    const AttitudeSample& pred = predicted[k + 1];
    // C = P_f P_p^-1, with both symmetric: C^T = P_p^-1 P_f.
    Eigen::Matrix3d C = pred.covariance.ldlt().solve(s.covariance).transpose();
    if (!C.allFinite()) C.setIdentity();  // P_p singular: a held step (Q = 0)
    const Vec3<double> d = LogQuat(next.q * pred.q.conjugate());
    s.q = (ExpQuat<double>(Vec3<double>(C * d)) * s.q).normalized();
    Eigen::Matrix3d P = s.covariance + C * (next.covariance - pred.covariance) * C.transpose();
    s.covariance = 0.5 * (P + P.transpose());
  }
}

}  // namespace trace_internal
}  // namespace imu
}  // namespace pemcal
