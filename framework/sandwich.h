// The sandwich ("Huber-White", robust) covariance of a maximum-likelihood or
// M-estimate:
//
//   C = I^-1 J I^-1
//
// with I the Fisher information (the "bread", Objective::Evaluate) and J the
// outer product of the per-sample scores (the "meat",
// Objective::ScoreOuterProduct), both n x n over the free parameters and in
// the units 1 / (theta_i theta_j); C is in theta_i theta_j. When the noise
// model is right, E[J] = I and C is about I^-1; when it is wrong (heavier
// tails, outliers, a misstated Sigma) J measures the actual spread of the
// scores and C stays a consistent covariance of the estimate where I^-1 does
// not.
//
// What I as bread does not cover: an estimate whose estimating equation
// depends on theta through data weights that are held fixed while I is
// formed (the frozen robust weights of framework/robust.h). The derivative
// of the weights belongs in the bread, and I leaves it out; GeneralSandwich
// takes such a bread.
#ifndef PEMCAL_FRAMEWORK_SANDWICH_H_
#define PEMCAL_FRAMEWORK_SANDWICH_H_

#include <Eigen/Core>

namespace pemcal {

/// I^-1 J I^-1 (symmetric) by a Cholesky solve. A matrix of NaN (n x n) when
/// I is not positive definite, I and J differ in shape or either is not
/// finite. A positive definite but nearly singular I is the caller's concern
/// (framework/identifiability.h).
Eigen::MatrixXd SandwichCovariance(const Eigen::MatrixXd& fisher, const Eigen::MatrixXd& J);

/// A^-1 J A^-T (symmetrised) by LU, for a bread A that need not be
/// symmetric (the derivative of a refrozen gradient, optimizers/
/// frozen_weights.h). A matrix of NaN when A is singular, the shapes differ
/// or either is not finite.
Eigen::MatrixXd GeneralSandwich(const Eigen::MatrixXd& A, const Eigen::MatrixXd& J);

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_SANDWICH_H_
