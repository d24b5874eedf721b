// Is every free parameter determined by the data? An eigen-analysis of the
// Fisher information.
//
// The Fisher information I (free x free) is first scaled to unit diagonal,
// I~ = S I S with S = diag(I_ii^-1/2), so that parameters of different units
// compare; its eigenvalues then lie in [0, n], and an eigenvalue lambda of I~
// means that the combination along its eigenvector is known 1/sqrt(lambda)
// times worse than its entries would be alone (lambda = 1 - |rho| for two
// parameters with correlation rho). A direction is *weak* when lambda is
// below `threshold` (default 1e-3: a combination more than 30 times worse
// determined than its parts, correlation beyond 0.999); the estimate is
// then reported but flagged not identifiable, with the parameters the weak
// direction involves (loadings above 0.3 of the unit eigenvector).
//
// Why 1e-3 (measured, tests/models/identifiability_threshold_test.cc): the
// documented weak recordings give 7.5e-5 (imucal's session with the
// gyroscope gain and bias free), 1.2e-7 (one turn about x) and 5e-13 (one
// turn about z from level); every bundled real log with its own config and
// the simulated poster protocol give 0.076 to 0.25. 1e-3 is 13 times above
// the largest weak case and 76 times below the smallest good one; the
// earlier 1e-6 passed the imucal case (6e-6 at the point where that fit
// stopped).
#ifndef PEMCAL_FRAMEWORK_IDENTIFIABILITY_H_
#define PEMCAL_FRAMEWORK_IDENTIFIABILITY_H_

#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

namespace pemcal {

/// Scaled eigenvalue below which a direction is not identifiable. The
/// optimizers use the same value: they neither step along such a direction
/// nor count its gradient in the convergence test (optimizers/optimizer.h),
/// since the data do not determine it; the verdict reports it instead.
inline constexpr double kIdentifiabilityThreshold = 1e-3;

struct WeakDirection {
  double eigenvalue = 0.0;  ///< of the unit-diagonal Fisher information
  /// (entry name, loading) of the entries with |loading| > 0.3, largest first.
  std::vector<std::pair<std::string, double>> involved;
};

struct IdentifiabilityReport {
  bool identifiable = true;
  double threshold = kIdentifiabilityThreshold;
  Eigen::VectorXd eigenvalues;      ///< of the unit-diagonal Fisher information, ascending
  std::vector<WeakDirection> weak;  ///< weakest first
  Eigen::MatrixXd covariance;       ///< inverse Fisher information (NaN when singular)
  Eigen::MatrixXd correlation;      ///< from the covariance (NaN when singular)
};

IdentifiabilityReport AnalyzeIdentifiability(const Eigen::MatrixXd& fisher,
                                             const std::vector<std::string>& names,
                                             double threshold = kIdentifiabilityThreshold);

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_IDENTIFIABILITY_H_
