#include "models/imu/sphere_fit.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>

namespace pemcal {
namespace imu {
namespace {

// p = (T00, T01, T02, T11, T12, T22, b0, b1, b2).
constexpr int kP = 9;
using Params = Eigen::Matrix<double, kP, 1>;

Eigen::Matrix3d TOf(const Params& p) {
  Eigen::Matrix3d T;
  T << p[0], p[1], p[2], 0.0, p[3], p[4], 0.0, 0.0, p[5];
  return T;
}

// Weighted residuals sqrt(n_j) (|T (y_j - b)| - r) and, when J is given,
// their Jacobian; false when a calibrated mean is zero.
bool Residuals(const Params& p,
               const std::vector<Eigen::Vector3d>& y,
               const std::vector<int>& n,
               double r,
               Eigen::VectorXd* e,
               Eigen::MatrixXd* J) {
  const int m = static_cast<int>(y.size());
  const Eigen::Matrix3d T = TOf(p);
  const Eigen::Vector3d b = p.tail<3>();
  e->resize(m);
  if (J) J->resize(m, kP);
  for (int j = 0; j < m; ++j) {
    const double w = std::sqrt(static_cast<double>(n[j]));
    const Eigen::Vector3d d = y[j] - b;
    const Eigen::Vector3d u = T * d;
    const double norm = u.norm();
    if (!(norm > 0.0)) return false;
    (*e)[j] = w * (norm - r);
    if (!J) continue;
    const Eigen::Vector3d g = u / norm;  // d|u|/du
    // d|u|/dT_ik = g_i d_k (upper entries); d|u|/db = -T^T g.
    const double dT[6] = {
        g[0] * d[0], g[0] * d[1], g[0] * d[2], g[1] * d[1], g[1] * d[2], g[2] * d[2]};
    for (int c = 0; c < 6; ++c) (*J)(j, c) = w * dT[c];
    J->row(j).tail<3>() = -w * (T.transpose() * g).transpose();
  }
  return true;
}

}  // namespace

SphereFit FitSphere(const std::vector<Eigen::Vector3d>& means,
                    const std::vector<int>& counts,
                    double r) {
  SphereFit fit;
  const int m = static_cast<int>(means.size());
  if (m < kP + 1 || static_cast<int>(counts.size()) != m || !(r > 0.0)) {
    fit.why = std::to_string(m) + " rests (at least " + std::to_string(kP + 1) + " needed)";
    return fit;
  }
  double mean_norm = 0.0;
  long total = 0;
  for (int j = 0; j < m; ++j) {
    mean_norm += counts[j] * means[j].norm();
    total += counts[j];
  }
  mean_norm /= static_cast<double>(total);
  if (!(mean_norm > 0.0)) {
    fit.why = "rest means of zero norm";
    return fit;
  }
  Params p = Params::Zero();
  p[0] = p[3] = p[5] = r / mean_norm;
  Eigen::VectorXd e, e_try;
  Eigen::MatrixXd J;
  if (!Residuals(p, means, counts, r, &e, &J)) {
    fit.why = "a rest mean of zero norm";
    return fit;
  }
  double cost = e.squaredNorm(), lambda = 1e-3;
  bool converged = false;
  for (fit.iterations = 0; fit.iterations < 100 && !converged; ++fit.iterations) {
    const Eigen::Matrix<double, kP, kP> A = J.transpose() * J;
    const Params g = J.transpose() * e;
    bool accepted = false;
    for (int attempt = 0; attempt < 30 && !accepted; ++attempt) {
      Eigen::Matrix<double, kP, kP> M = A;
      M.diagonal() += lambda * A.diagonal().cwiseMax(1e-12);
      const Params step = M.ldlt().solve(-g);
      const Params trial = p + step;
      if (Residuals(trial, means, counts, r, &e_try, nullptr) && e_try.squaredNorm() <= cost) {
        converged = step.norm() <= 1e-12 * (1.0 + p.norm()) ||
                    cost - e_try.squaredNorm() <= 1e-15 * (1.0 + cost);
        p = trial;
        cost = e_try.squaredNorm();
        Residuals(p, means, counts, r, &e, &J);
        lambda = std::max(lambda / 10.0, 1e-12);
        accepted = true;
      } else {
        lambda *= 10.0;
      }
    }
    if (!accepted) converged = true;  // no step lowers the cost: at its minimum
  }
  // Determined: every direction of the (column-scaled) J^T J carries
  // information, its smallest eigenvalue at least 1e-6 of the largest. Rests
  // in only 6 gravity directions (+-x, +-y, +-z: 6 equations for 9 numbers)
  // leave one that the rests' noise lifts to about (sigma / g)^2 of the
  // largest (6e-9 on simulated hand turns); the weakest determined geometry
  // among the bundled logs is imucal's session at 2.6e-5, the others
  // 0.06-0.10.
  const Eigen::Matrix<double, kP, kP> A = J.transpose() * J;
  const Params s = A.diagonal().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
  const Eigen::Matrix<double, kP, kP> scaled = s.asDiagonal() * A * s.asDiagonal();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, kP, kP>> eig(scaled);
  const Eigen::Matrix3d T = TOf(p);
  fit.rms_residual = std::sqrt(cost / static_cast<double>(total));
  // Determinacy first: rests in too few distinct attitudes (6 for +-x,
  // +-y, +-z against 9 entries) leave the fit wandering along the free
  // directions, so it also fails to converge, and that is not the reason.
  if (!(eig.eigenvalues()[0] > 1e-6 * eig.eigenvalues()[kP - 1])) {
    fit.why = "the rests' attitudes do not determine every entry";
  } else if (!converged) {
    fit.why = "the fit did not converge in 100 iterations";
  } else if (!(T.diagonal().minCoeff() > 0.0)) {
    fit.why = "a reflected solution";
  } else {
    fit.ok = true;
    fit.D = T.inverse();
    fit.D(1, 0) = fit.D(2, 0) = fit.D(2, 1) = 0.0;  // exactly upper triangular
    fit.b = p.tail<3>();
  }
  return fit;
}

}  // namespace imu
}  // namespace pemcal
