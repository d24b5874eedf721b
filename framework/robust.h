// Robust variants of the prediction-error likelihood, by frozen weights.
//
// A heavy-tailed innovation density is a Gaussian scale mixture: e_k ~
// N(0, S_k / w_k) with a random weight w_k. Given the weights, the cost is the
// ordinary Gaussian prediction-error cost with the measurement noise R_k
// replaced by R_k / w_k, which the EKF also uses in its update (so an
// outlier neither enters the cost at full weight nor corrupts the state).
// The weights depend on theta through the innovations; recomputing them
// inside the cost would make it non-smooth (Huber) or change its
// stationary points with every evaluation. So they are frozen during one
// minimisation and recomputed at its estimate between minimisations
// (iteratively reweighted ML; for Student-t this is the EM weight step), until
// no weight changes by more than a tolerance.
//
// With d2 = e^T S^-1 e the squared Mahalanobis distance of an innovation of
// dimension m under its nominal S (weight 1):
//   gaussian:  w = 1
//   student_t: w = (nu + m) / (nu + d2)          (nu degrees of freedom)
//   huber:     w = 1 if sqrt(d2) <= c, else c / sqrt(d2)
// Student-t weights exceed 1 for d2 < m: near-zero innovations count a
// little more, as the t density is more peaked than the Gaussian.
#ifndef PEMCAL_FRAMEWORK_ROBUST_H_
#define PEMCAL_FRAMEWORK_ROBUST_H_

#include <cmath>
#include <string>

namespace pemcal {

enum class RobustLoss { kGaussian, kStudentT, kHuber };

struct RobustOptions {
  RobustLoss loss = RobustLoss::kGaussian;
  /// Student-t degrees of freedom. 4 keeps a finite variance and still
  /// down-weights a 10-sigma spike to 7/104 ~ 0.07 of its Gaussian weight.
  double dof = 4.0;
  /// Huber threshold c on the Mahalanobis distance sqrt(d2). 3 is about the
  /// 97th percentile of the distance of a 3-dimensional Gaussian innovation,
  /// so clean data keep weight 1 almost everywhere.
  double huber_threshold = 3.0;
  /// Outer iterations (minimise, then recompute the weights) at most.
  int max_outer_iterations = 10;
  /// Stop when no weight changes by more than this between outer iterations.
  double weight_tolerance = 0.01;
};

class ConfigNode;
/// Reads a `robust` section: loss (gaussian | student_t | huber), dof,
/// huber_threshold, max_outer_iterations, weight_tolerance; every key
/// optional (the defaults above), errors reported to the node.
RobustOptions ParseRobustOptions(const ConfigNode& robust);

/// "gaussian", "student_t", "huber".
inline std::string ToString(RobustLoss loss) {
  switch (loss) {
    case RobustLoss::kGaussian:
      return "gaussian";
    case RobustLoss::kStudentT:
      return "student_t";
    case RobustLoss::kHuber:
      return "huber";
  }
  return "gaussian";
}

/// The weight of an innovation of dimension `dim` with squared Mahalanobis
/// distance `mahalanobis2` under its nominal covariance (see the file comment).
inline double RobustWeight(const RobustOptions& o, double mahalanobis2, int dim) {
  switch (o.loss) {
    case RobustLoss::kGaussian:
      return 1.0;
    case RobustLoss::kStudentT:
      return (o.dof + dim) / (o.dof + mahalanobis2);
    case RobustLoss::kHuber: {
      const double d = std::sqrt(mahalanobis2);
      return d <= o.huber_threshold ? 1.0 : o.huber_threshold / d;
    }
  }
  return 1.0;
}

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_ROBUST_H_
