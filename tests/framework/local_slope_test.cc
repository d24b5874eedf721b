// Local slopes (framework/local_slope.h): accuracy on a smooth signal and
// exactness on a cubic, the one-sided choice at a step, the reported
// variance against the spread of the slopes of noisy lines, and the
// adaptive width on slow and fast turns.
#include "framework/local_slope.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

namespace pemcal {
namespace {

std::vector<double> Times(int n, double dt) {
  std::vector<double> t(n);
  for (int k = 0; k < n; ++k) t[k] = 100.0 + k * dt;  // away from 0: relative times matter
  return t;
}

// y = (sin(w t), cos(2 w t), t^2) with a fixed half-width of 5 samples
// (T = 0.01 s): the centred cubic's error is the fifth derivative's term,
// 190.7 T^4 y^(5) / 120 (190.7: the coefficient on i of a least-squares fit
// of i^5 by (i, i^3), i = -5..5), 3.9e-6 for the second component
// ((2 w)^5 = 243); a line through the same samples would be off by
// 10 T^2 y''' = 2.7e-2.
TEST(LocalSlope, FollowsASmoothSignal) {
  const double dt = 0.01, w = 1.5;
  const std::vector<double> t = Times(400, dt);
  std::vector<Eigen::Vector3d> y;
  for (double tk : t) y.emplace_back(std::sin(w * tk), std::cos(2 * w * tk), tk * tk);
  // A noise floor of 1e-8 (s.d. 1e-4) accepts the centred cubic, whose
  // residual variance here is about 1e-10; with a floor of 0 nothing is
  // explained by noise and the one-sided cubics would be compared on the
  // shape alone.
  const LocalSlopes s = EstimateLocalSlopes(t, y, {0, 400}, 0.05, 0.05, 1e-8);
  const double bound = 190.7 * std::pow(dt, 4) * std::pow(2 * w, 5) / 120.0;
  for (int k = 10; k < 390; ++k) {
    const Eigen::Vector3d truth(w * std::cos(w * t[k]), -2 * w * std::sin(2 * w * t[k]), 2 * t[k]);
    EXPECT_LT((s.slope[k] - truth).cwiseAbs().maxCoeff(), 1.05 * bound) << "k = " << k;
  }
}

// A cubic in time has exact slopes at every sample, the ends included (the
// one-sided and clipped windows are cubics too); a line would be off by the
// curvature there: the mirror of the fit's degree.
TEST(LocalSlope, IsExactOnACubic) {
  const double dt = 0.01;
  const std::vector<double> t = Times(120, dt);
  std::vector<Eigen::Vector3d> y;
  auto at = [](double tau) {
    return Eigen::Vector3d(2.0 * tau * tau * tau - tau, -0.5 * tau * tau, 3.0 * tau);
  };
  auto slope = [](double tau) { return Eigen::Vector3d(6.0 * tau * tau - 1.0, -tau, 3.0); };
  for (double tk : t) y.push_back(at(tk - 100.6));
  const LocalSlopes s = EstimateLocalSlopes(t, y, {0, 120}, 0.0, 0.2, 1e-6);
  for (int k = 0; k < 120; ++k) {
    EXPECT_LT((s.slope[k] - slope(t[k] - 100.6)).norm(), 1e-7) << "k = " << k;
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
  // 11 samples at T = 0.01 s, i = -5..5: [(X^T X)^-1]_11 of the cubic is
  // S6 / (S2 S6 - S4^2) / T^2 with S2 = 110, S4 = 1958, S6 = 41030 (sums of
  // i^2, i^4, i^6), 603.8 s^-2 (a line's would be 1 / (S2 T^2) = 90.9).
  EXPECT_NEAR(s.variance[50], 4.0 * 41030.0 / (110.0 * 41030.0 - 1958.0 * 1958.0) / 1e-4, 1e-6);
}

// The adaptive window on a noisy rate that is slow, then fast: 0.5 sin(0.5 t)
// for 10 s, then hand turns, 90 deg in 0.25 s (w = (A/T)(1 - cos(2 pi t/T)),
// peak 12.6 rad/s and 150 rad/s^2) with 0.25 s between them, sampled at
// 100 Hz with noise of s.d. 0.005 rad/s. On the slow part the widest cubic
// is taken: its error is the noise's, far below the narrowest window's; on
// the turns the shape pushes the width down, and the error stays far below
// a fixed 0.2 s window's (whose cubic cannot follow a 0.25 s turn) and
// within 1.5 % of the peak angular acceleration (measured 0.9 %; the
// adaptive line that preceded the cubic was off by 16 %, 26 rad/s^2 RMS).
TEST(LocalSlope, TheWindowNarrowsWhereTheSignalCurves) {
  const double dt = 0.01, sigma = 0.005, turn = 0.25, amplitude = M_PI / 2;
  const std::vector<double> t = Times(1500, dt);
  std::mt19937_64 rng(11);
  std::normal_distribution<double> normal(0.0, sigma);
  std::vector<Eigen::Vector3d> y;
  std::vector<double> truth;
  double peak = 0.0;
  for (int k = 0; k < 1500; ++k) {
    const double tau = k * dt;
    double v = 0.0, a = 0.0;
    if (tau < 10.0) {
      v = 0.5 * std::sin(0.5 * tau);
      a = 0.25 * std::cos(0.5 * tau);
    } else {
      const double phase = std::fmod(tau - 10.0, 2.0 * turn);  // a turn, then as long a rest
      if (phase < turn) {
        const double w0 = 2.0 * M_PI / turn;
        v = amplitude / turn * (1.0 - std::cos(w0 * phase));
        a = amplitude / turn * w0 * std::sin(w0 * phase);
      }
    }
    peak = std::max(peak, std::abs(a));
    truth.push_back(a);
    y.emplace_back(v + normal(rng), normal(rng), normal(rng));
  }
  auto rms = [&](const LocalSlopes& s, int b, int e) {
    double sum = 0.0;
    for (int k = b; k < e; ++k) sum += std::pow(s.slope[k][0] - truth[k], 2);
    return std::sqrt(sum / (e - b));
  };
  const LocalSlopes adaptive = EstimateLocalSlopes(t, y, {0, 1500}, 0.0, 0.2, sigma * sigma);
  const LocalSlopes narrow = EstimateLocalSlopes(t, y, {0, 1500}, 0.02, 0.02, sigma * sigma);
  const LocalSlopes wide = EstimateLocalSlopes(t, y, {0, 1500}, 0.2, 0.2, sigma * sigma);
  // Away from the switch at 10 s and the ends.
  EXPECT_LT(rms(adaptive, 50, 950), 0.1 * rms(narrow, 50, 950));
  EXPECT_LT(rms(adaptive, 1050, 1450), 0.1 * rms(wide, 1050, 1450));
  EXPECT_LT(rms(adaptive, 1050, 1450), 0.015 * peak);
  std::printf(
      "slow part: adaptive %.4f, 0.02 s %.4f; turns (peak %.0f rad/s^2): adaptive %.3f, "
      "0.2 s %.3f\n",
      rms(adaptive, 50, 950),
      rms(narrow, 50, 950),
      peak,
      rms(adaptive, 1050, 1450),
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
