#include "framework/sandwich.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <limits>

namespace pemcal {

Eigen::MatrixXd SandwichCovariance(const Eigen::MatrixXd& fisher, const Eigen::MatrixXd& J) {
  const Eigen::Index n = fisher.rows();
  const Eigen::MatrixXd nan =
      Eigen::MatrixXd::Constant(n, n, std::numeric_limits<double>::quiet_NaN());
  if (fisher.cols() != n || J.rows() != n || J.cols() != n || !fisher.allFinite() ||
      !J.allFinite()) {
    return nan;
  }
  // LLT rather than LDLT: LDLT also factors semi-definite and indefinite
  // matrices without complaint, and a Fisher information that is not
  // positive definite has no inverse to report.
  const Eigen::LLT<Eigen::MatrixXd> llt(fisher);
  if (llt.info() != Eigen::Success) return nan;
  // I^-1 J I^-1 = I^-1 (I^-1 J)^T, as I and J are symmetric.
  const Eigen::MatrixXd left = llt.solve(J);
  const Eigen::MatrixXd C = llt.solve(left.transpose());
  if (!C.allFinite()) return nan;
  return 0.5 * (C + C.transpose());
}

Eigen::MatrixXd GeneralSandwich(const Eigen::MatrixXd& A, const Eigen::MatrixXd& J) {
  const Eigen::Index n = A.rows();
  const Eigen::MatrixXd nan =
      Eigen::MatrixXd::Constant(n, n, std::numeric_limits<double>::quiet_NaN());
  if (A.cols() != n || J.rows() != n || J.cols() != n || !A.allFinite() || !J.allFinite()) {
    return nan;
  }
  const Eigen::FullPivLU<Eigen::MatrixXd> lu(A);
  if (!lu.isInvertible()) return nan;
  const Eigen::MatrixXd Ai = lu.inverse();
  const Eigen::MatrixXd C = Ai * J * Ai.transpose();
  return 0.5 * (C + C.transpose());
}

}  // namespace pemcal
