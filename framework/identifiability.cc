#include "framework/identifiability.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

namespace pemcal {

IdentifiabilityReport AnalyzeIdentifiability(const Eigen::MatrixXd& fisher,
                                             const std::vector<std::string>& names,
                                             double threshold) {
  IdentifiabilityReport r;
  r.threshold = threshold;
  const int n = static_cast<int>(fisher.rows());
  Eigen::VectorXd scale(n);
  for (int i = 0; i < n; ++i) scale[i] = fisher(i, i) > 0 ? 1.0 / std::sqrt(fisher(i, i)) : 0.0;
  const Eigen::MatrixXd scaled = scale.asDiagonal() * fisher * scale.asDiagonal();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(scaled);
  r.eigenvalues = eig.eigenvalues();
  for (int k = 0; k < n; ++k) {
    if (r.eigenvalues[k] >= threshold) break;
    WeakDirection w;
    w.eigenvalue = r.eigenvalues[k];
    const Eigen::VectorXd v = eig.eigenvectors().col(k);
    for (int i = 0; i < n; ++i) {
      if (std::abs(v[i]) > 0.3) w.involved.push_back({names[i], v[i]});
    }
    std::sort(w.involved.begin(), w.involved.end(), [](const auto& a, const auto& b) {
      return std::abs(a.second) > std::abs(b.second);
    });
    r.weak.push_back(w);
  }
  // A parameter with no information at all is weak whatever the spectrum says.
  for (int i = 0; i < n; ++i) {
    if (scale[i] == 0.0) r.weak.push_back({0.0, {{names[i], 1.0}}});
  }
  r.identifiable = r.weak.empty();
  const double nan = std::nan("");
  if (r.identifiable) {
    r.covariance = fisher.inverse();
    const Eigen::VectorXd sd = r.covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
    r.correlation = r.covariance.cwiseQuotient(sd * sd.transpose());
  } else {
    r.covariance = Eigen::MatrixXd::Constant(n, n, nan);
    r.correlation = Eigen::MatrixXd::Constant(n, n, nan);
  }
  return r;
}

}  // namespace pemcal
