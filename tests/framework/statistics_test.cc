// The chi-square distribution (framework/statistics.h) against tabulated
// quantiles (Abramowitz & Stegun, table 26.8, to the digits given there) and
// closed forms.
#include "framework/statistics.h"

#include <gtest/gtest.h>

#include <cmath>

namespace pemcal {
namespace {

TEST(ChiSquare, QuantilesMatchTheTable) {
  // p = 0.999: dof 1, 2, 3, 6, 9, 30.
  EXPECT_NEAR(ChiSquareQuantile(0.999, 1), 10.828, 1e-3);
  EXPECT_NEAR(ChiSquareQuantile(0.999, 2), 13.816, 1e-3);
  EXPECT_NEAR(ChiSquareQuantile(0.999, 3), 16.266, 1e-3);
  EXPECT_NEAR(ChiSquareQuantile(0.999, 6), 22.458, 1e-3);
  EXPECT_NEAR(ChiSquareQuantile(0.999, 9), 27.877, 1e-3);
  EXPECT_NEAR(ChiSquareQuantile(0.999, 30), 59.703, 1e-3);
  EXPECT_NEAR(ChiSquareQuantile(0.95, 3), 7.815, 1e-3);
  EXPECT_NEAR(ChiSquareQuantile(0.5, 2), 2.0 * std::log(2.0), 1e-10);
}

TEST(ChiSquare, CdfMatchesClosedForms) {
  // dof 2: 1 - exp(-x/2), on both sides of the series / fraction switch.
  for (double x : {0.1, 1.0, 3.9, 4.1, 20.0, 80.0}) {
    EXPECT_NEAR(ChiSquareCdf(x, 2), 1.0 - std::exp(-x / 2.0), 1e-13) << x;
  }
  // dof 1: erf(sqrt(x/2)).
  for (double x : {0.01, 0.5, 2.0, 10.0}) {
    EXPECT_NEAR(ChiSquareCdf(x, 1), std::erf(std::sqrt(x / 2.0)), 1e-13) << x;
  }
  EXPECT_EQ(ChiSquareCdf(0.0, 3), 0.0);
  EXPECT_EQ(ChiSquareCdf(-1.0, 3), 0.0);
}

}  // namespace
}  // namespace pemcal
