// Distribution functions the likelihood-ratio tests and the consistency
// checks need: the chi-square distribution for any number of degrees of
// freedom (no table of quantiles hard-wired per dimension).
#ifndef PEMCAL_FRAMEWORK_STATISTICS_H_
#define PEMCAL_FRAMEWORK_STATISTICS_H_

namespace pemcal {

/// P(X <= x) for X ~ chi^2(dof): the regularized lower incomplete gamma
/// function P(dof/2, x/2), by its series below a + 1 and its continued
/// fraction above (relative accuracy about 1e-14). dof >= 1; 0 for x <= 0.
double ChiSquareCdf(double x, int dof);

/// The x with ChiSquareCdf(x, dof) = p, 0 < p < 1, by bisection on the CDF
/// to 1e-12 relative. chi^2(3) at 0.999: 16.266; chi^2(6): 22.458.
double ChiSquareQuantile(double p, int dof);

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_STATISTICS_H_
