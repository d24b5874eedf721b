// The optimizer-facing objective: doubles only, virtual, no model types.
//
// x is the vector of free parameters (ParameterLayout::FreeIndices order).
// Evaluate() returns false when the objective cannot be evaluated at x (the
// optimizer should then shorten its step); outputs are nullable.
// The curvature is the Fisher information (expected Hessian of the negative
// log-likelihood), PSD by construction:
//   I_ij = sum_t [ de_i^T S^-1 de_j + 1/2 tr(S^-1 dS_i S^-1 dS_j) ].
// ScoreOuterProduct() gives the other half of robust (sandwich) standard
// errors, which stay valid when the noise model is wrong.
#ifndef PEMCAL_FRAMEWORK_OBJECTIVE_H_
#define PEMCAL_FRAMEWORK_OBJECTIVE_H_

#include <Eigen/Core>
#include <vector>

namespace pemcal {

/// How many times each kind of evaluation ran (for reports and benchmarks).
struct EvaluationCounts {
  long cost = 0;       ///< evaluations of the cost alone
  long gradient = 0;   ///< evaluations with the gradient
  long curvature = 0;  ///< evaluations with the Fisher curvature
};

class Objective {
 public:
  virtual ~Objective() = default;
  virtual int NumParameters() const = 0;
  /// cost is required; gradient (size n) and fisher (n x n) may be null.
  /// Returns false when x is outside the domain (non-PD S, non-finite).
  virtual bool Evaluate(const Eigen::VectorXd& x,
                        double* cost,
                        Eigen::VectorXd* gradient,
                        Eigen::MatrixXd* fisher) const = 0;
  /// Whether Evaluate can fill `fisher`.
  virtual bool HasCurvature() const { return true; }
  /// The outer product of the per-sample scores at x (n x n, the units of
  /// the Fisher information): J = sum_t s_t s_t^T with s_t = d l_t / dx the
  /// derivative of one sample's term of the cost (filter innovation or
  /// auxiliary term), the "meat" of the sandwich covariance
  /// (framework/sandwich.h). Returns false when the objective does not
  /// support it (the default) or cannot be evaluated at x. Not an Evaluate:
  /// it is not counted and does not touch any remembered evaluation.
  virtual bool ScoreOuterProduct(const Eigen::VectorXd& /*x*/, Eigen::MatrixXd* /*J*/) const {
    return false;
  }
  /// An objective may remember its last evaluation (the Fisher at an
  /// optimizer's final x is asked for again by the uncertainty step). Called
  /// when the data behind it change (refrozen weights), so that the memory
  /// is not reused.
  virtual void ForgetCache() const {}
  /// Groups of the free parameters that an optimizer may step apart (one
  /// label per entry of x), or empty: 1 for the parameters of a noise
  /// covariance, 0 for the others. Their Fisher information has almost no
  /// cross terms, although far from the optimum the cost has them
  /// (optimizers/gauss_newton.h, "split step").
  virtual std::vector<int> StepGroups() const { return {}; }
  /// Threads one evaluation may use (1: the calling thread only). Results do
  /// not depend on it, bit for bit; an objective that cannot use more threads
  /// ignores it.
  virtual void SetThreads(int /*threads*/) {}

  const EvaluationCounts& counts() const { return counts_; }
  void ResetCounts() const { counts_ = EvaluationCounts(); }

 protected:
  void Count(bool gradient, bool fisher) const {
    if (fisher) {
      ++counts_.curvature;
    } else if (gradient) {
      ++counts_.gradient;
    } else {
      ++counts_.cost;
    }
  }

 private:
  mutable EvaluationCounts counts_;
};

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_OBJECTIVE_H_
