#include "models/imu/motion_smoother.h"

#include <Eigen/Cholesky>

#include "framework/rotation.h"

namespace pemcal {
namespace imu {
namespace motion_internal {

Mat<double, 6, 6> SmootherGain(const Mat<double, 6, 6>& P_f,
                               const Mat<double, 6, 6>& F,
                               const Mat<double, 6, 6>& P_p) {
  // The rows and columns of P_p with a nonzero diagonal (a covariance's
  // zero diagonal entry has a zero row and column).
  int index[6];
  int n = 0;
  for (int i = 0; i < 6; ++i) {
    if (P_p(i, i) > 0.0) index[n++] = i;
  }
  Mat<double, 6, 6> C = Mat<double, 6, 6>::Zero();
  if (n == 0) return C;
  Eigen::MatrixXd S(n, n), B(n, 6);
  const Mat<double, 6, 6> FP = F * P_f;  // C^T = P_p^+ F P_f
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < n; ++c) S(r, c) = P_p(index[r], index[c]);
    B.row(r) = FP.row(index[r]);
  }
  Eigen::MatrixXd Ct = S.ldlt().solve(B);
  if (!Ct.allFinite()) {
    // The active block singular: a held step (F = I, Q = 0) on a singular
    // P_f, where nothing changes between the samples.
    Ct.setZero();
    for (int r = 0; r < n; ++r) Ct(r, index[r]) = 1.0;
  }
  for (int r = 0; r < n; ++r) C.col(index[r]) = Ct.row(r).transpose();
  return C;
}

void SmoothMotion(const std::vector<MotionSample>& predicted,
                  const std::vector<char>& has_predicted,
                  const std::vector<Mat<double, 6, 6>>& transition,
                  std::vector<MotionSample>* out) {
  // Backward from the last sample; a sample not predicted from its
  // predecessor starts a part, where the chain stops (the previous part's
  // last sample keeps its filtered value).
  for (int k = static_cast<int>(out->size()) - 2; k >= 0; --k) {
    if (!has_predicted[k + 1]) continue;
    MotionSample& s = (*out)[k];
    const MotionSample& next = (*out)[k + 1];
    const MotionSample& pred = predicted[k + 1];
    const Mat<double, 6, 6> C = SmootherGain(s.P, transition[k], pred.P);
    Vec<double, 6> d;
    d.head<3>() = LogQuat(next.x.q * pred.x.q.conjugate());
    d.tail<3>() = next.x.a - pred.x.a;
    const Vec<double, 6> dx = C * d;
    s.x.q = (ExpQuat<double>(Vec3<double>(dx.head<3>())) * s.x.q).normalized();
    s.x.a += dx.tail<3>();
    const Mat<double, 6, 6> P = s.P + C * (next.P - pred.P) * C.transpose();
    s.P = 0.5 * (P + P.transpose());
  }
}

void ToAttitudes(const std::vector<MotionSample>& states,
                 const std::vector<double>& t,
                 std::vector<AttitudeSample>* out) {
  out->assign(t.size(), AttitudeSample{});
  for (std::size_t k = 0; k < t.size(); ++k) {
    const Quat<double>& q = states[k].x.q;
    (*out)[k].t = t[k];
    (*out)[k].q = Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z());
    (*out)[k].covariance = states[k].P.topLeftCorner<3, 3>();
  }
}

}  // namespace motion_internal
}  // namespace imu
}  // namespace pemcal
