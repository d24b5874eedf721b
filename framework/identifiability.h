// Is every free parameter determined by the data? An eigen-analysis of the
// Fisher information.
//
// The Fisher information I (free x free) is first scaled to unit diagonal,
// I~ = S I S with S = diag(I_ii^-1/2), so that parameters of different units
// compare; its eigenvalues then lie in [0, n], and an eigenvalue lambda of I~
// means that the combination along its eigenvector is known 1/sqrt(lambda)
// times worse than its entries would be alone (lambda = 1 - rho^2 for two
// parameters with correlation rho). A direction is *weak* when lambda is
// below `threshold` (default 1e-6: a combination at least 1000 times worse
// determined than its parts, correlation above 0.9999995); the estimate is
// then reported but flagged not identifiable, with the parameters the weak
// direction involves (loadings above 0.3 of the unit eigenvector).
#ifndef PEMCAL_FRAMEWORK_IDENTIFIABILITY_H_
#define PEMCAL_FRAMEWORK_IDENTIFIABILITY_H_

#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

namespace pemcal {

struct WeakDirection {
  double eigenvalue = 0.0;  ///< of the unit-diagonal Fisher information
  /// (entry name, loading) of the entries with |loading| > 0.3, largest first.
  std::vector<std::pair<std::string, double>> involved;
};

struct IdentifiabilityReport {
  bool identifiable = true;
  double threshold = 1e-6;
  Eigen::VectorXd eigenvalues;      ///< of the unit-diagonal Fisher information, ascending
  std::vector<WeakDirection> weak;  ///< weakest first
  Eigen::MatrixXd covariance;       ///< inverse Fisher information (NaN when singular)
  Eigen::MatrixXd correlation;      ///< from the covariance (NaN when singular)
};

IdentifiabilityReport AnalyzeIdentifiability(const Eigen::MatrixXd& fisher,
                                             const std::vector<std::string>& names,
                                             double threshold = 1e-6);

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_IDENTIFIABILITY_H_
