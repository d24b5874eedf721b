// Small objectives with known minima for the optimizer tests.
//
// QuadraticObjective: V = 1/2 (x - a)^T A (x - a) + c, Fisher = A (exact
// Hessian, so one Gauss-Newton step lands on a). RosenbrockObjective: the
// least-squares Rosenbrock V = 1/2 (r1^2 + r2^2), r1 = 10 (x2 - x1^2),
// r2 = 1 - x1, minimum 0 at (1, 1), Fisher = J^T J. Either can be given a
// domain (Evaluate returns false where x[0] > domain_max) and a budget after
// which Evaluate throws, to test the backends' failure handling.
#ifndef PEMCAL_TESTS_OPTIMIZERS_TEST_OBJECTIVES_H_
#define PEMCAL_TESTS_OPTIMIZERS_TEST_OBJECTIVES_H_

#include <Eigen/Core>
#include <limits>
#include <stdexcept>

#include "framework/objective.h"

namespace pemcal {
namespace testing {

class TestObjective : public Objective {
 public:
  bool Evaluate(const Eigen::VectorXd& x,
                double* cost,
                Eigen::VectorXd* gradient,
                Eigen::MatrixXd* fisher) const final {
    Count(gradient != nullptr, fisher != nullptr);
    if (++calls_ > throw_after_)
      throw std::runtime_error("test objective: evaluation budget spent");
    if (x[0] > domain_max_) return false;
    Compute(x, cost, gradient, fisher);
    return true;
  }
  /// Evaluate returns false where x[0] > value.
  void set_domain_max(double value) { domain_max_ = value; }
  /// Evaluate throws std::runtime_error from call number calls + 1 on.
  void set_throw_after(long calls) { throw_after_ = calls; }
  long calls() const { return calls_; }

 protected:
  virtual void Compute(const Eigen::VectorXd& x,
                       double* cost,
                       Eigen::VectorXd* gradient,
                       Eigen::MatrixXd* fisher) const = 0;

 private:
  double domain_max_ = std::numeric_limits<double>::infinity();
  long throw_after_ = std::numeric_limits<long>::max();
  mutable long calls_ = 0;
};

class QuadraticObjective : public TestObjective {
 public:
  QuadraticObjective(Eigen::MatrixXd A, Eigen::VectorXd a, double c = 0.0)
      : A_(std::move(A)), a_(std::move(a)), c_(c) {}
  int NumParameters() const override { return static_cast<int>(a_.size()); }
  const Eigen::VectorXd& minimum() const { return a_; }

 protected:
  void Compute(const Eigen::VectorXd& x,
               double* cost,
               Eigen::VectorXd* gradient,
               Eigen::MatrixXd* fisher) const override {
    const Eigen::VectorXd d = x - a_;
    *cost = 0.5 * d.dot(A_ * d) + c_;
    if (gradient) *gradient = A_ * d;
    if (fisher) *fisher = A_;
  }

 private:
  Eigen::MatrixXd A_;
  Eigen::VectorXd a_;
  double c_;
};

class RosenbrockObjective : public TestObjective {
 public:
  int NumParameters() const override { return 2; }

 protected:
  void Compute(const Eigen::VectorXd& x,
               double* cost,
               Eigen::VectorXd* gradient,
               Eigen::MatrixXd* fisher) const override {
    const Eigen::Vector2d r(10.0 * (x[1] - x[0] * x[0]), 1.0 - x[0]);
    Eigen::Matrix2d J;
    J << -20.0 * x[0], 10.0, -1.0, 0.0;
    *cost = 0.5 * r.squaredNorm();
    if (gradient) *gradient = J.transpose() * r;
    if (fisher) *fisher = J.transpose() * J;
  }
};

/// A well-conditioned 3-parameter quadratic with minimum (1, -2, 0.5).
inline QuadraticObjective MakeQuadratic() {
  Eigen::MatrixXd A(3, 3);
  A << 4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0;
  return QuadraticObjective(A, Eigen::Vector3d(1.0, -2.0, 0.5), 7.0);
}

}  // namespace testing
}  // namespace pemcal

#endif  // PEMCAL_TESTS_OPTIMIZERS_TEST_OBJECTIVES_H_
