// The Rauch-Tung-Striebel smoother of an IMU filter whose state carries the
// body's own acceleration (models/imu/body_motion.h): x = (q_nb, a), error
// state (eta, delta a) in R^6, a process whose F is not the identity.
//
// With the filtered (x_f, P_f) and predicted (x_p, P_p) states of each
// sample and F_k the transition of the step k -> k + 1, backward over each
// part from x_s = x_f, P_s = P_f at its last sample:
//   C_k   = P_f,k F_k^T P_p,k+1^+
//   d     = x_s,k+1 (-) x_p,k+1 = (Log(q_s,k+1 (.) q_p,k+1^-1), a_s,k+1 - a_p,k+1)
//   x_s,k = x_f,k (+) C_k d     = (Exp(C_k d)_eta (.) q_f,k, a_f,k + (C_k d)_a)
//   P_s,k = P_f,k + C_k (P_s,k+1 - P_p,k+1) C_k^T
// (+) and (-) are the process's retraction and its inverse: eta is the
// navigation-frame left deviation, so (-) is the Log of q_s q_p^-1.
//
// The pseudo-inverse. Into a rest sample the process sets a = 0 exactly
// (F_aa = 0, Q_aa = 0), so P_p,k+1 is zero in its a-rows and a-columns.
// P_p = F P_f F^T + Q, so the columns of F P_f lie in the range of P_p, and
// C^T = P_p^+ F P_f solves P_p C^T = F P_f; any other solution differs from
// it only along the null space of P_p, which d (a_s = a_p = 0 there) and
// P_s - P_p (zero there) never excite. pemcal solves over the rows and
// columns of P_p with a nonzero diagonal and sets C's other columns to 0
// (F_aa = 0 makes them 0 anyway). A held step (dt = 0, F = I, Q = 0) with
// a singular attitude block falls back to C = I there, as the 3-state
// smoother of attitude_trace.h does.
//
// F_k is recomputed here from what the cost's definition knows: its
// process's Propagate at x_f,k with the step's input and period (so the
// moving flag of sample k + 1, dt and tau are the filter's), or I on a
// held step. No change to the cost's sink concept is needed.
#ifndef PEMCAL_MODELS_IMU_MOTION_SMOOTHER_H_
#define PEMCAL_MODELS_IMU_MOTION_SMOOTHER_H_

#include <Eigen/Core>
#include <type_traits>
#include <utility>
#include <vector>

#include "framework/ekf.h"
#include "framework/model_plugin.h"
#include "models/imu/body_motion.h"

namespace pemcal {
namespace imu {

namespace motion_internal {

/// A state of the motion filter and the covariance of its error.
struct MotionSample {
  MotionState<double> x;
  Mat<double, 6, 6> P = Mat<double, 6, 6>::Zero();
};

/// Records the filtered and predicted states of every sample.
struct MotionTraceSink {
  std::vector<MotionSample>* filtered;
  std::vector<MotionSample>* predicted;
  std::vector<char>* has_predicted;  ///< sample k was predicted from k - 1
  template <int M>
  void operator()(int, const Innovation<double, M>&) {}
  template <int M>
  void Auxiliary(int, const Innovation<double, M>&) {}
  void State(int k, const MotionState<double>& x, const Mat<double, 6, 6>& P) {
    (*filtered)[k] = {x, P};
  }
  void Predicted(int k, const MotionState<double>& x, const Mat<double, 6, 6>& P) {
    (*predicted)[k] = {x, P};
    (*has_predicted)[k] = 1;
  }
};

/// C = P_f F^T P_p^+ (file comment).
Mat<double, 6, 6> SmootherGain(const Mat<double, 6, 6>& P_f,
                               const Mat<double, 6, 6>& F,
                               const Mat<double, 6, 6>& P_p);

/// The backward pass of the file comment, in place on the filtered *out;
/// transition[k] is F_k (used where has_predicted[k + 1]).
void SmoothMotion(const std::vector<MotionSample>& predicted,
                  const std::vector<char>& has_predicted,
                  const std::vector<Mat<double, 6, 6>>& transition,
                  std::vector<MotionSample>* out);

/// The attitude of each sample: q and the attitude block of P.
void ToAttitudes(const std::vector<MotionSample>& states,
                 const std::vector<double>& t,
                 std::vector<AttitudeSample>* out);

}  // namespace motion_internal

/// The process of a cost's filter (with theta in double).
template <class Cost>
using ProcessOf = std::decay_t<decltype(std::declval<const Cost&>()
                                            .definition()
                                            .MakeSystem(static_cast<const double*>(nullptr))
                                            .process)>;

/// True when a cost's filter state is MotionState<double> (body_motion.h).
template <class Cost>
inline constexpr bool kHasMotionState =
    std::is_same_v<typename ProcessOf<Cost>::State, MotionState<double>>;

/// F_k of every step k -> k + 1 where has_predicted[k + 1] (else I), from
/// the cost's process at the filtered states (file comment).
template <class Cost>
std::vector<Mat<double, 6, 6>> MotionTransitions(
    const Cost& cost,
    const Eigen::VectorXd& theta,
    const std::vector<motion_internal::MotionSample>& filtered,
    const std::vector<char>& has_predicted) {
  using Process = ProcessOf<Cost>;
  const auto& def = cost.definition();
  const auto system = def.MakeSystem(theta.data());
  std::vector<Mat<double, 6, 6>> F(filtered.size(), Mat<double, 6, 6>::Identity());
  for (std::size_t k = 0; k + 1 < filtered.size(); ++k) {
    if (!has_predicted[k + 1]) continue;
    const int i = static_cast<int>(k);
    if constexpr (ekf_internal::HoldsAtZeroPeriod<Process>::value) {
      if (def.Period(i) == 0.0) continue;  // held: the filter skipped the step (F = I)
    }
    Mat<double, 6, 6> Q;
    system.process.Propagate(filtered[k].x, def.Input(i), def.Period(i), &F[k], &Q);
  }
  return F;
}

/// The filtered and predicted states of every sample from one pass of a
/// motion-state cost (entries no part covers stay zero); false when the
/// filter cannot be run at theta.
template <class Cost>
bool MotionTrace(const Cost& cost,
                 const Eigen::VectorXd& theta,
                 std::size_t num_samples,
                 std::vector<motion_internal::MotionSample>* filtered,
                 std::vector<motion_internal::MotionSample>* predicted,
                 std::vector<char>* has_predicted) {
  filtered->assign(num_samples, {});
  predicted->assign(num_samples, {});
  has_predicted->assign(num_samples, 0);
  motion_internal::MotionTraceSink sink{filtered, predicted, has_predicted};
  double v = 0.0;
  return cost.Evaluate(theta.data(), &v, sink);
}

/// The smoothed states (x_s, P_s) of every sample from one pass of any
/// PredictionErrorCost whose state is MotionState (entries of samples no
/// part covers stay zero). False when the filter cannot be run at theta.
template <class Cost>
bool SmoothedMotionStates(const Cost& cost,
                          const Eigen::VectorXd& theta,
                          std::size_t num_samples,
                          std::vector<motion_internal::MotionSample>* out) {
  std::vector<motion_internal::MotionSample> predicted;
  std::vector<char> has_predicted;
  if (!MotionTrace(cost, theta, num_samples, out, &predicted, &has_predicted)) return false;
  motion_internal::SmoothMotion(
      predicted, has_predicted, MotionTransitions(cost, theta, *out, has_predicted), out);
  return true;
}

/// The RTS-smoothed attitude of a motion-state cost, one entry per sample
/// as SmoothedAttitudes of attitude_trace.h (which calls this for such a
/// cost). False when the filter cannot be run at theta.
template <class Cost>
bool SmoothedMotionAttitudes(const Cost& cost,
                             const Eigen::VectorXd& theta,
                             const std::vector<double>& t,
                             std::vector<AttitudeSample>* out) {
  std::vector<motion_internal::MotionSample> states;
  if (!SmoothedMotionStates(cost, theta, t.size(), &states)) return false;
  motion_internal::ToAttitudes(states, t, out);
  return true;
}

}  // namespace imu
}  // namespace pemcal

#endif  // PEMCAL_MODELS_IMU_MOTION_SMOOTHER_H_
