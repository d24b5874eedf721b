// The rest detector finds the rests of a simulated poster-protocol log,
// leaves out the quiet stretches of a slow turn, and takes knocks out of
// rests.
#include "framework/stationary.h"

#include <gtest/gtest.h>

#include <cmath>

#include "models/accgyro/accgyro_simulator.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

TEST(Stationary, FindsTheRestsOfThePosterProtocol) {
  accgyro::SimulationOptions sim = testing::PosterSimulation();
  sim.acc_sigma = 0.05;
  sim.gyro_sigma = 0.005;
  const Sequence seq = accgyro::Simulate(sim, 3, nullptr);
  const StationaryResult r = DetectStationary(seq, seq.parts[0], StationaryOptions());
  // Profile: rest 1 s, turn 4 s, rest 1 s, turn, rest, turn, rest: 4 rests.
  ASSERT_EQ(r.segments.size(), 4u);
  // Each detected rest lies inside a true rest (a window's half-width of
  // margin is lost at each end, never more than the rest itself).
  const double rest_starts[4] = {0.0, 5.0, 10.0, 15.0};
  for (int i = 0; i < 4; ++i) {
    EXPECT_GE(seq.t[r.segments[i].begin], rest_starts[i] - 1e-9);
    EXPECT_LE(seq.t[r.segments[i].end - 1], rest_starts[i] + 1.0);
    EXPECT_GE(r.segments[i].size(), 50);
  }
  // No turn sample is flagged as rest.
  for (int k = 150; k < 450; ++k) EXPECT_FALSE(r.at_rest[k]) << k;
}

// The Huang-Hendeby-Skog motion (80 Hz, 0.1 rad/s turns with a random rate
// of 0.05 rad/s, their noise levels) after a 5 s rest: the windowed test
// alone takes quiet stretches of the turns for rests, in which the sensor
// turns by degrees (the mirror below shows it on these seeds). With the
// consistency check, a kept rest turns by at most what the check lets
// through: on each axis the 0.5 deg/s creep allowance plus 4 s.d. of the
// two means' difference, over the rest's length (sqrt(3) of it in all).
TEST(Stationary, SlowTurnsLeaveNoRestThatTurns) {
  accgyro::SimulationOptions sim;
  sim.sample_rate_hz = 80.0;
  sim.acc_sigma = 0.02 * std::sqrt(80.0);
  sim.gyro_sigma = 8.7e-4 * std::sqrt(80.0);
  sim.smooth_turns = true;
  sim.rate_perturbation = 0.05;
  sim.gyro_bias = Eigen::Vector3d(0.01, 0.012, 0.009);
  sim.profile.push_back({5.0, -1, 0.0});
  for (int axis = 0; axis < 6; ++axis) sim.profile.push_back({2 * M_PI / 0.1, axis, 2 * M_PI});
  StationaryOptions loose;
  loose.consistency_check = false;
  auto turned_deg = [](const accgyro::SimulatedTruth& truth, const SampleRange& s) {
    return truth.orientation[s.begin].angularDistance(truth.orientation[s.end - 1]) * 180.0 / M_PI;
  };
  auto bound_deg = [&](const Sequence& seq, const SampleRange& s, int n_ref) {
    const double mean_sd = sim.gyro_sigma * std::sqrt(1.0 / s.size() + 1.0 / n_ref);
    return std::sqrt(3.0) * (0.5 + 4.0 * mean_sd * 180.0 / M_PI) *
           (seq.t[s.end - 1] - seq.t[s.begin] + 1.0 / sim.sample_rate_hz);
  };
  int turning_rests_without_check = 0;
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    accgyro::SimulatedTruth truth;
    const Sequence seq = accgyro::Simulate(sim, seed, &truth);
    const StationaryResult r = DetectStationary(seq, seq.parts[0], StationaryOptions());
    ASSERT_GE(r.segments.size(), 1u);
    EXPECT_GE(r.segments.front().size(), 350);  // most of the 400 samples of the rest
    const int n_ref = r.segments.front().size();
    for (const SampleRange& s : r.segments) {
      EXPECT_LE(turned_deg(truth, s), bound_deg(seq, s, n_ref))
          << "seed " << seed << ": the rest at " << seq.t[s.begin] << "-" << seq.t[s.end - 1]
          << " s turns";
    }
    for (const SampleRange& s : DetectStationary(seq, seq.parts[0], loose).segments) {
      turning_rests_without_check += turned_deg(truth, s) > bound_deg(seq, s, n_ref);
    }
  }
  EXPECT_GE(turning_rests_without_check, 4);
}

// Knocks inside a rest (framework/stationary.h): long rests of MEMS-like
// noise (10 s each at 100 Hz, 2 s turns between) lose no sample at 8 robust
// s.d.; a knock the windowed detector does not see (one sample 0.5 m/s^2
// off, 17 s.d.; its 0.5 s window's spread stays below the threshold) is
// taken out with its ringing (5 s.d. on each side) and nothing else, splits
// its rest in two and is listed; knock_sigma: 0 keeps it in.
TEST(Stationary, TakesKnocksOutOfRests) {
  accgyro::SimulationOptions sim;
  sim.acc_sigma = 0.03;
  sim.gyro_sigma = 0.003;
  sim.profile = {
      {10.0, -1, 0.0}, {2.0, 0, M_PI / 2}, {10.0, -1, 0.0}, {2.0, 1, M_PI / 2}, {10.0, -1, 0.0}};
  Sequence seq = accgyro::Simulate(sim, 5, nullptr);
  const StationaryResult clean = DetectStationary(seq, seq.parts[0], StationaryOptions());
  ASSERT_EQ(clean.segments.size(), 3u);
  EXPECT_TRUE(clean.knocks.empty());
  // The knock in the middle of the second rest (t = 17 s).
  const int k0 = 1700;
  ASSERT_TRUE(clean.at_rest[k0]);
  seq.acc[k0 - 1] += Eigen::Vector3d(0.15, 0.0, 0.0);
  seq.acc[k0] += Eigen::Vector3d(0.4, -0.3, 0.2);
  seq.acc[k0 + 1] += Eigen::Vector3d(0.0, 0.0, -0.15);
  StationaryOptions off;
  off.knock_sigma = 0.0;
  const StationaryResult kept = DetectStationary(seq, seq.parts[0], off);
  ASSERT_EQ(kept.segments.size(), 3u);  // the windowed detector keeps the rest whole
  EXPECT_TRUE(kept.knocks.empty());
  EXPECT_TRUE(kept.at_rest[k0]);
  const StationaryResult r = DetectStationary(seq, seq.parts[0], StationaryOptions());
  EXPECT_EQ(r.knocks, (std::vector<int>{k0 - 1, k0, k0 + 1}));
  ASSERT_EQ(r.segments.size(), 4u);
  EXPECT_EQ(r.segments[1].begin, kept.segments[1].begin);
  EXPECT_EQ(r.segments[1].end, k0 - 1);
  EXPECT_EQ(r.segments[2].begin, k0 + 2);
  EXPECT_EQ(r.segments[2].end, kept.segments[1].end);
  for (int k : r.knocks) EXPECT_FALSE(r.at_rest[k]) << k;
}

TEST(Stationary, MeanAndCovarianceOfARange) {
  const std::vector<Eigen::Vector3d> v = {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(3, 0, 0)};
  Eigen::Vector3d m;
  Eigen::Matrix3d c;
  MeanAndCovariance(v, {0, 2}, &m, &c);
  EXPECT_DOUBLE_EQ(m.x(), 2.0);
  EXPECT_DOUBLE_EQ(c(0, 0), 2.0);  // unbiased: ((1-2)^2 + (3-2)^2) / 1
}

}  // namespace
}  // namespace pemcal
