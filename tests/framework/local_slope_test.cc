// Local slopes (framework/local_slope.h): accuracy on a smooth signal, the
// one-sided choice at a step, and the reported variance against the spread
// of the slopes of noisy lines.
#include <cmath>
#include <cstdio>
#include <random>

#include <gtest/gtest.h>

#include "framework/local_slope.h"

namespace pemcal {
namespace {

std::vector<double> Times(int n, double dt) {
  std::vector<double> t(n);
  for (int k = 0; k < n; ++k) t[k] = 100.0 + k * dt;  // away from 0: relative times matter
  return t;
}

// y = (sin(w t), cos(2 w t), t^2): the centred line's error is the third
// derivative times h^2 / 10 (uniform samples, large n), well below 1e-3 here.
TEST(LocalSlope, FollowsASmoothSignal) {
  const double dt = 0.01, w = 1.5;
  const std::vector<double> t = Times(400, dt);
  std::vector<Eigen::Vector3d> y;
  for (double tk : t) y.emplace_back(std::sin(w * tk), std::cos(2 * w * tk), tk * tk);
  const LocalSlopes s = EstimateLocalSlopes(t, y, {0, 400}, 0.05, 0.05, 0.0);
  for (int k = 10; k < 390; ++k) {
    const Eigen::Vector3d truth(w * std::cos(w * t[k]), -2 * w * std::sin(2 * w * t[k]),
                                2 * t[k]);
    // third derivatives: w^3, 8 w^3, 0; h = 0.05 s.
    EXPECT_LT((s.slope[k] - truth).cwiseAbs().maxCoeff(), 8 * w * w * w * 0.05 * 0.05 / 10 * 1.2)
        << "k = " << k;
  }
}

// A rate that steps (a turn that starts at once): every sample lies on a
// flat stretch, so its slope is 0; a centred line across the step would
// report step / (about 1.3 h) at the samples next to it.
TEST(LocalSlope, TakesTheSideWithoutAStep) {
  const std::vector<double> t = Times(200, 0.01);
  std::vector<Eigen::Vector3d> y;
  for (int k = 0; k < 200; ++k) y.emplace_back(k < 100 ? 0.0 : 3.0, 0.0, k < 100 ? 1.0 : -1.0);
  const LocalSlopes s = EstimateLocalSlopes(t, y, {0, 200}, 0.05, 0.05, 1e-6);
  for (int k = 0; k < 200; ++k) EXPECT_LT(s.slope[k].norm(), 1e-9) << "k = " << k;
}

// Lines plus white noise of s.d. sigma: over 2000 draws the spread of the
// slope at one sample matches the reported variance (its mean) to 10 % (the
// sampling error of a variance from 2000 draws is 3 %).
TEST(LocalSlope, ReportedVarianceMatchesTheSpread) {
  const double dt = 0.01, sigma = 0.02;
  const std::vector<double> t = Times(101, dt);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> normal(0.0, sigma);
  double sum2 = 0.0, reported = 0.0;
  const int draws = 2000, k = 50;
  for (int d = 0; d < draws; ++d) {
    std::vector<Eigen::Vector3d> y;
    for (double tk : t) {
      y.emplace_back(0.3 * tk + normal(rng), -2.0 * tk + normal(rng), 1.0 + normal(rng));
    }
    const LocalSlopes s = EstimateLocalSlopes(t, y, {0, 101}, 0.05, 0.05, 0.0);
    sum2 += (s.slope[k] - Eigen::Vector3d(0.3, -2.0, 0.0)).squaredNorm() / 3.0;
    reported += s.variance[k];
  }
  EXPECT_NEAR(sum2 / draws, reported / draws, 0.1 * reported / draws);
  // The floor: a noise variance far above the residuals is what is reported.
  std::vector<Eigen::Vector3d> flat(101, Eigen::Vector3d::Zero());
  const LocalSlopes s = EstimateLocalSlopes(t, flat, {0, 101}, 0.05, 0.05, 4.0);
  // 11 samples at 0.01 s: sum (t - tbar)^2 = 0.011 s^2.
  EXPECT_NEAR(s.variance[50], 4.0 / 0.011, 1e-6);
}

// The adaptive window on a noisy signal that is slow, then fast: a rate
// rising as 0.5 sin(0.5 t) for 10 s, then 3 sin(6 t) for 5 s, with noise of
// s.d. 0.01. Half-widths 0.025-0.2 s: on the slow part the widest line is
// taken and its error is the noise's (about 0.01 / sqrt(0.55) / ... , well
// below a fixed 0.025 s window's); on the fast part the curvature pushes
// the width down, and the error stays far below a fixed 0.2 s window's
// (whose curvature error there is 108 * 0.04 / 10 = 0.43 rad/s^2).
TEST(LocalSlope, TheWindowNarrowsWhereTheSignalCurves) {
  const double dt = 0.01, sigma = 0.01;
  const std::vector<double> t = Times(1500, dt);
  std::mt19937_64 rng(11);
  std::normal_distribution<double> normal(0.0, sigma);
  std::vector<Eigen::Vector3d> y;
  std::vector<double> truth;
  for (int k = 0; k < 1500; ++k) {
    const double tau = k * dt;
    const double v = tau < 10.0 ? 0.5 * std::sin(0.5 * tau) : 3.0 * std::sin(6.0 * (tau - 10.0));
    truth.push_back(tau < 10.0 ? 0.25 * std::cos(0.5 * tau) : 18.0 * std::cos(6.0 * (tau - 10.0)));
    y.emplace_back(v + normal(rng), normal(rng), normal(rng));
  }
  auto rms = [&](const LocalSlopes& s, int b, int e) {
    double sum = 0.0;
    for (int k = b; k < e; ++k) sum += std::pow(s.slope[k][0] - truth[k], 2);
    return std::sqrt(sum / (e - b));
  };
  const LocalSlopes adaptive = EstimateLocalSlopes(t, y, {0, 1500}, 0.025, 0.2, sigma * sigma);
  const LocalSlopes narrow = EstimateLocalSlopes(t, y, {0, 1500}, 0.025, 0.025, sigma * sigma);
  const LocalSlopes wide = EstimateLocalSlopes(t, y, {0, 1500}, 0.2, 0.2, sigma * sigma);
  // Away from the switch at 10 s (a kink of the rate) and the ends.
  EXPECT_LT(rms(adaptive, 50, 950), 0.3 * rms(narrow, 50, 950));
  EXPECT_LT(rms(adaptive, 1050, 1450), 0.5 * rms(wide, 1050, 1450));
  std::printf("slow part: adaptive %.4f, 0.025 s %.4f; fast part: adaptive %.4f, 0.2 s %.4f\n",
              rms(adaptive, 50, 950), rms(narrow, 50, 950), rms(adaptive, 1050, 1450),
              rms(wide, 1050, 1450));
}

TEST(LocalSlope, ShortRangesAreFlat) {
  const std::vector<double> t = Times(2, 0.01);
  const std::vector<Eigen::Vector3d> y = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones()};
  const LocalSlopes s = EstimateLocalSlopes(t, y, {0, 2}, 0.05, 0.05, 1.0);
  ASSERT_EQ(s.slope.size(), 2u);
  EXPECT_EQ(s.slope[1], Eigen::Vector3d::Zero());
}

}  // namespace
}  // namespace pemcal
