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
// Speed: as in FisherSink, the score rows of several samples are buffered and
// folded into J by one fixed-size product (framework/buffered_gram.h).
#ifndef PEMCAL_FRAMEWORK_SCORE_SINK_H_
#define PEMCAL_FRAMEWORK_SCORE_SINK_H_

#include "framework/dual.h"

#include "framework/buffered_gram.h"
#include "framework/ekf.h"

namespace pemcal {

template <int N>
class ScoreSink {
 public:
  ScoreSink() { score_sum_.setZero(); }

  template <int M>
  void operator()(int /*k*/, const Innovation<Dual<N>, M>& inn) {
    const Eigen::Matrix<double, 1, N> s = 0.5 * (inn.mahalanobis2.v + inn.log_det_S.v).transpose();
    gram_.template NextRows<1>() = s;
    score_sum_ += s;
  }
  /// Auxiliary likelihood terms (framework/prediction_error_cost.h) are terms
  /// of the same sum and count the same way.
  template <int M>
  void Auxiliary(int k, const Innovation<Dual<N>, M>& inn) {
    (*this)(k, inn);
  }

  /// J = sum_t s_t s_t^T over every innovation seen so far.
  const Eigen::Matrix<double, N, N>& outer_product() const { return gram_.sum(); }
  /// sum_t s_t: the gradient of the cost over the same terms.
  const Eigen::Matrix<double, 1, N>& score_sum() const { return score_sum_; }

 private:
  // One row per sample; 32 rows keep the buffer small at the widest Jet.
  BufferedGram<N, 32> gram_;
  Eigen::Matrix<double, 1, N> score_sum_;
};

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_SCORE_SINK_H_
