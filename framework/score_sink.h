// Accumulates the outer product of the per-sample scores from a dual-number pass:
// the "meat" J of the sandwich covariance I^-1 J I^-1 (framework/sandwich.h).
//
// Each innovation (of the filter or an auxiliary term) adds
//   l_t = 1/2 (e_t^T S_t^-1 e_t + log det S_t)
// to the cost (framework/prediction_error_cost.h). Its derivative lanes, one
// per free parameter, are the score contribution
//   s_t = d l_t / d theta = 1/2 (d mahalanobis2 + d log_det_S),
// read from the lanes .v, and the sink sums
//   J = sum_t s_t s_t^T   (N x N; the units of the Fisher information,
//                          1 / (theta_i theta_j); unused lanes stay zero).
// The scores of a prediction-error likelihood are martingale differences at
// the true parameters (e_t is the part of y_t that the past does not predict),
// so they are uncorrelated across t and J estimates the covariance of the
// gradient without any model for it; at the truth of a correct model E[J] is
// the Fisher information. sum_t s_t is the gradient of V (kept as a check).
// O(1) memory.
//
// Speed: as in FisherSink, the score rows go to a window of
// framework/lockstep_gram.h, which folds many samples into J at once.
#ifndef PEMCAL_FRAMEWORK_SCORE_SINK_H_
#define PEMCAL_FRAMEWORK_SCORE_SINK_H_

#include "framework/dual.h"
#include "framework/ekf.h"
#include "framework/lockstep_gram.h"

namespace pemcal {

template <int N>
class ScoreSink {
 public:
  /// The rows go to `out` (this pass's lanes of a LockstepGram).
  explicit ScoreSink(LockstepGram::Writer* out) : out_(out) { score_sum_.setZero(); }

  template <int M>
  void operator()(int /*k*/, const Innovation<Dual<N>, M>& inn) {
    const Eigen::Matrix<double, 1, N> s = 0.5 * (inn.mahalanobis2.v + inn.log_det_S.v).transpose();
    double* row = out_->Next(1);
    for (int c = 0; c < out_->count(); ++c) row[c] = s[c];
    score_sum_ += s;
  }
  /// Auxiliary likelihood terms (framework/prediction_error_cost.h) are terms
  /// of the same sum and count the same way.
  template <int M>
  void Auxiliary(int k, const Innovation<Dual<N>, M>& inn) {
    (*this)(k, inn);
  }

  /// sum_t s_t over this pass's lanes: the gradient of the cost over the same terms.
  const Eigen::Matrix<double, 1, N>& score_sum() const { return score_sum_; }

 private:
  LockstepGram::Writer* out_;
  Eigen::Matrix<double, 1, N> score_sum_;
};

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_SCORE_SINK_H_
