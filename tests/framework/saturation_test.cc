// framework/saturation.h: which samples are clipped, and their repair.
#include "framework/saturation.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

namespace pemcal {
namespace {

// A 100 Hz log: a 2 s rest (noise 0.005 about 0), then raised-cosine
// pulses on axis x (peak `peak`, 0.25 s) separated by 1 s rests; axis z
// reads 9.81 throughout (gravity, quantised to 0.01 so that its largest
// value repeats), axis y only noise.
struct PulseLog {
  std::vector<double> t;
  std::vector<Vec3<double>> values, truth;
  std::vector<SampleRange> rests;
};

PulseLog MakePulseLog(double peak, int pulses) {
  PulseLog log;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 0.005);
  const double dt = 0.01;
  auto rest = [&](int n) {
    const int begin = static_cast<int>(log.t.size());
    for (int i = 0; i < n; ++i) {
      log.t.push_back(log.t.size() * dt);
      const Vec3<double> v(noise(rng), noise(rng), std::round((9.81 + noise(rng)) * 100) / 100);
      log.truth.push_back(v);
    }
    log.rests.push_back({begin, begin + n});
  };
  rest(200);
  for (int p = 0; p < pulses; ++p) {
    for (int i = 0; i < 25; ++i) {
      log.t.push_back(log.t.size() * dt);
      const double s = std::sin(M_PI * (i + 0.5) / 25.0);
      log.truth.push_back(Vec3<double>((p % 2 ? -1 : 1) * peak * s * s + noise(rng),
                                       noise(rng),
                                       std::round((9.81 + noise(rng)) * 100) / 100));
    }
    rest(100);
  }
  log.values = log.truth;
  return log;
}

void Clip(PulseLog* log, double level) {
  for (auto& v : log->values) v = v.cwiseMax(-level).cwiseMin(level);
}

TEST(Saturation, FindsTheClippedRunsOfAnAxis) {
  PulseLog log = MakePulseLog(12.6, 4);
  Clip(&log, 8.73);
  const Saturation s = DetectSaturation(log.values, log.rests, SaturationOptions());
  ASSERT_EQ(s.levels.size(), 2u);  // +8.73 and -8.73 on x
  int expected = 0;
  for (const auto& v : log.truth) expected += std::abs(v[0]) >= 8.73;
  for (const ClipLevel& c : s.levels) {
    EXPECT_EQ(c.axis, 0);
    EXPECT_EQ(std::abs(c.level), 8.73);
    EXPECT_EQ(c.runs, 2);  // two pulses of each sign
  }
  EXPECT_EQ(s.levels[0].samples + s.levels[1].samples, expected);
  EXPECT_EQ(s.count(), expected);
  for (std::size_t k = 0; k < log.values.size(); ++k) {
    EXPECT_EQ(s.clipped[k] != 0, std::abs(log.truth[k][0]) >= 8.73) << k;
  }
}

// The mirrors: an unclipped pulse whose top is read twice (a quantised
// smooth peak), an axis whose largest value is its rest reading repeated,
// and detection switched off.
TEST(Saturation, LeavesPeaksRestReadingsAndQuietAxesAlone) {
  PulseLog log = MakePulseLog(12.6, 2);
  int top = 0;
  for (std::size_t k = 0; k < log.values.size(); ++k) {
    if (log.values[k][0] > log.values[top][0]) top = static_cast<int>(k);
  }
  log.values[top + 1][0] = log.values[top][0];  // the largest value read twice
  const Saturation s = DetectSaturation(log.values, log.rests, SaturationOptions());
  EXPECT_TRUE(s.levels.empty());
  EXPECT_EQ(s.count(), 0);
  // Axis z's largest value (9.8x, repeated at rest) is no clip either: it
  // lies inside the rest readings, and its rests hold values (checked
  // above: no level at all). Three samples at the top of x are:
  log.values[top + 2][0] = log.values[top][0];
  EXPECT_EQ(DetectSaturation(log.values, log.rests, SaturationOptions()).count(), 3);
  Clip(&log, 8.73);
  SaturationOptions off;
  off.min_run = 0;
  EXPECT_EQ(DetectSaturation(log.values, log.rests, off).count(), 0);
  EXPECT_EQ(DetectSaturation(log.values, {}, SaturationOptions()).count(), 0);
}

// A noise-free log: its rests hold their value, and so does a turn at
// constant rate, which is no clip.
TEST(Saturation, NoiseFreeConstantRatesAreNoClips) {
  std::vector<Vec3<double>> v(600, Vec3<double>::Zero());
  for (int k = 200; k < 400; ++k) v[k] = Vec3<double>(1.5, 0.0, -0.7);
  const Saturation s = DetectSaturation(v, {{0, 200}, {400, 600}}, SaturationOptions());
  EXPECT_EQ(s.count(), 0);
  // The mirror: with noise at rest, the same plateau is a clip.
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, 0.005);
  for (int k = 0; k < 600; ++k) {
    if (k < 200 || k >= 400) v[k] = Vec3<double>(noise(rng), noise(rng), noise(rng));
  }
  EXPECT_EQ(DetectSaturation(v, {{0, 200}, {400, 600}}, SaturationOptions()).count(), 200);
}

// The repair of a clipped raised-cosine pulse (clipped at 55-87 % of its
// peak): within a tenth of what the clip took, well inside the repair's
// s.d., and never inside the level. Measured: what the repair leaves is at
// most 0.038 of what the clip took and 0.056 of the repair's s.d. (level 11,
// the second pulse); the bounds are 1.45x and 1.43x these.
TEST(Saturation, RepairRecoversTheLostArea) {
  for (const double level : {7.0, 8.73, 11.0}) {
    PulseLog log = MakePulseLog(12.6, 2);
    Clip(&log, level);
    const Saturation s = DetectSaturation(log.values, log.rests, SaturationOptions());
    const RepairedValues r = RepairClipped(log.t, log.values, s);
    // Per pulse (the second is negative): the sums over its clipped samples
    // of what the clip took, what the repair left (signed, so that a bias
    // shows) and the repair's s.d.
    double lost[2] = {0, 0}, left[2] = {0, 0}, sd[2] = {0, 0};
    for (std::size_t k = 0; k < log.values.size(); ++k) {
      if (!s.clipped[k]) {
        EXPECT_EQ(r.values[k], log.values[k]);
        EXPECT_EQ(r.error_sd[k].norm(), 0.0);
        continue;
      }
      EXPECT_GE(std::abs(r.values[k][0]), level);
      const int pulse = log.values[k][0] < 0.0;
      const double sign = pulse ? -1.0 : 1.0;
      lost[pulse] += sign * (log.truth[k][0] - log.values[k][0]);
      left[pulse] += sign * (log.truth[k][0] - r.values[k][0]);
      sd[pulse] += r.error_sd[k][0];
    }
    for (int p = 0; p < 2; ++p) {
      EXPECT_LT(std::abs(left[p]), 0.055 * lost[p]) << "level " << level << ", pulse " << p;
      EXPECT_LT(std::abs(left[p]), 0.08 * sd[p]) << "level " << level << ", pulse " << p;
      std::printf(
          "level %.2f, pulse %d: lost %.3f, left after the repair %.4f, its s.d. %.3f "
          "(sums over its samples)\n",
          level,
          p,
          lost[p],
          left[p],
          sd[p]);
    }
  }
}

// Shoulders that rise steeply into a long run (the fits put a peak of many
// times the level in its middle): the repair stays within twice the level.
TEST(Saturation, RepairStaysWithinTwiceTheLevel) {
  std::vector<double> t;
  std::vector<Vec3<double>> v;
  const double level = 8.0;
  auto add = [&](double x) {
    t.push_back(0.01 * t.size());
    v.push_back(Vec3<double>(x, 0.0, 0.0));
  };
  std::mt19937_64 rng(6);
  std::normal_distribution<double> noise(0.0, 0.005);
  for (int i = 0; i < 100; ++i) add(noise(rng));
  for (double x : {2.0, 4.0, 6.0, 7.5}) add(x);
  for (int i = 0; i < 40; ++i) add(level);
  for (double x : {7.5, 6.0, 4.0, 2.0}) add(x);
  for (int i = 0; i < 100; ++i) add(noise(rng));
  const Saturation s = DetectSaturation(v, {{0, 100}, {148, 248}}, SaturationOptions());
  ASSERT_EQ(s.count(), 40);
  const RepairedValues r = RepairClipped(t, v, s);
  double largest = 0.0;
  for (const auto& x : r.values) largest = std::max(largest, x[0]);
  EXPECT_GT(largest, level);
  EXPECT_LE(largest, 2.0 * level);
}

// A run without two unclipped neighbours on each side keeps the level,
// with the level itself as its s.d.
TEST(Saturation, RunAtTheEndKeepsTheLevel) {
  PulseLog log = MakePulseLog(12.6, 1);
  Clip(&log, 8.73);
  log.values.resize(212);  // ends inside the pulse
  log.t.resize(212);
  const Saturation s = DetectSaturation(log.values, {log.rests[0]}, SaturationOptions());
  ASSERT_EQ(s.levels.size(), 1u);
  const RepairedValues r = RepairClipped(log.t, log.values, s);
  EXPECT_EQ(r.values.back()[0], 8.73);
  EXPECT_EQ(r.error_sd.back()[0], 8.73);
}

}  // namespace
}  // namespace pemcal
