// The simulator's hand-held motion that the model does not describe
// (simulation.hand_acceleration_sigma, outliers.where, translation): each
// from its own random stream, so that with it off a seed's log is what it
// was before the option existed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "framework/config.h"
#include "framework/error.h"
#include "models/accgyro/accgyro_simulator.h"
#include "models/magnetometer/magnetometer_simulator.h"

namespace pemcal {
namespace accgyro {
namespace {

// FNV-1a over the bytes of every time, accelerometer and gyroscope sample.
std::uint64_t LogHash(const Sequence& s) {
  std::uint64_t h = 1469598103934665603ULL;
  auto add = [&h](double v) {
    unsigned char b[sizeof(double)];
    std::memcpy(b, &v, sizeof(double));
    for (unsigned char c : b) h = (h ^ c) * 1099511628211ULL;
  };
  for (int k = 0; k < s.size(); ++k) {
    add(s.t[k]);
    for (int i = 0; i < 3; ++i) add(s.acc[k][i]);
    for (int i = 0; i < 3; ++i) add(s.gyro[k][i]);
    if (!s.mag.empty()) {
      for (int i = 0; i < 3; ++i) add(s.mag[k][i]);
    }
  }
  return h;
}

// Every option that existed before the hand-held motion, on.
SimulationOptions EverythingElse() {
  SimulationOptions o;
  o.profile = SimulationOptions::PosterProfile();
  o.smooth_turns = true;
  o.lever_arm = Eigen::Vector3d(0.05, -0.02, 0.1);
  o.outlier_fraction = 0.05;
  o.rate_perturbation = 0.2;
  o.timing_jitter = 0.1;
  o.gain_sigma = 0.01;
  o.acc_bias_sigma = 0.1;
  o.gyro_bias_sigma = 0.01;
  o.acc_noise_log_sigma = 0.3;
  return o;
}

// With the new options off (their defaults) the logs are bit for bit those
// of the simulator before they existed: the hashes were printed by that
// simulator (libstdc++'s std::normal_distribution; another standard library
// draws other numbers). Any change of the log changes the hash.
TEST(HandheldSimulator, LogsWithTheNewOptionsOffAreUnchanged) {
  SimulationOptions plain;
  plain.profile = SimulationOptions::PosterProfile();
  const Sequence a = Simulate(plain, 3, nullptr), b = Simulate(EverythingElse(), 5, nullptr);
  EXPECT_EQ(LogHash(a), 16479733283768134651ULL);
  EXPECT_EQ(LogHash(b), 15004655181342746566ULL);
  // The magnetometer simulator runs the accgyro one on the same section.
  magnetometer::MagSimulationOptions m;
  m.inertial = plain;
  EXPECT_EQ(LogHash(magnetometer::SimulateMagnetometer(m, 4, nullptr, nullptr)),
            17625148358070430682ULL);
}

// Which samples are in a turn, from the profile (lround(duration / dt)
// samples a segment), independently of the simulator's own bookkeeping.
std::vector<bool> Moving(const SimulationOptions& o) {
  std::vector<bool> moving;
  for (int r = 0; r < o.repeat; ++r) {
    for (const ProfileSegment& seg : o.profile) {
      const long steps = std::lround(seg.duration_s * o.sample_rate_hz);
      moving.insert(moving.end(), steps, seg.axis >= 0);
    }
  }
  return moving;
}

SimulationOptions Poster(int repeat) {
  SimulationOptions o;
  o.profile = SimulationOptions::PosterProfile();
  o.repeat = repeat;
  o.gain << 1.05, 0.02, -0.03, 0.01, 0.96, 0.04, -0.02, 0.03, 1.02;
  o.acc_bias = Eigen::Vector3d(0.1, -0.2, 0.15);
  return o;
}

// A hand-held option changes only the accelerometer samples of the moving
// part, by D R^T a_n: the gyroscope, the times and every rest sample are bit
// for bit those of the run without it (its own random stream). The difference
// is D R^T a_n to 1e-12 (|f_b| ~ 10 m/s^2, rounding ~1e-15 per operation).
void ExpectOnlyTheHandAcceleration(const SimulationOptions& plain,
                                   const SimulationOptions& hand,
                                   std::uint64_t seed) {
  SimulatedTruth tp, th;
  const Sequence a = Simulate(plain, seed, &tp), b = Simulate(hand, seed, &th);
  const std::vector<bool> moving = Moving(plain);
  ASSERT_EQ(a.size(), static_cast<int>(moving.size()));
  ASSERT_EQ(b.size(), a.size());
  ASSERT_EQ(th.nav_acceleration.size(), moving.size());
  for (int k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a.t[k], b.t[k]);
    EXPECT_EQ(a.gyro[k], b.gyro[k]);
    EXPECT_EQ(tp.nav_acceleration[k], Eigen::Vector3d::Zero());
    if (!moving[k]) {
      EXPECT_EQ(a.acc[k], b.acc[k]) << k;
      EXPECT_EQ(th.nav_acceleration[k], Eigen::Vector3d::Zero()) << k;
      continue;
    }
    const Eigen::Matrix3d R = th.orientation[k].toRotationMatrix();
    const Eigen::Vector3d expected = th.gain * (R.transpose() * th.nav_acceleration[k]);
    EXPECT_LT((b.acc[k] - a.acc[k] - expected).norm(), 1e-12) << k;
  }
}

TEST(HandheldSimulator, WhiteAccelerationChangesOnlyTheMovingAccelerometerSamples) {
  const SimulationOptions plain = Poster(1);
  SimulationOptions white = plain;
  white.hand_acceleration_sigma = 0.5;
  ExpectOnlyTheHandAcceleration(plain, white, 11);
}

TEST(HandheldSimulator, TranslationChangesOnlyTheMovingAccelerometerSamples) {
  const SimulationOptions plain = Poster(1);
  SimulationOptions moved = plain;
  moved.translation = true;
  ExpectOnlyTheHandAcceleration(plain, moved, 12);
}

// The truth's acceleration is the sum of the white one and the
// translation's, each the same with or without the other (own streams); to
// 1e-15 (one rounding of numbers below 10).
TEST(HandheldSimulator, TruthAccelerationIsWhitePlusTranslation) {
  SimulationOptions white = Poster(1), moved = Poster(1);
  white.hand_acceleration_sigma = 0.5;
  moved.translation = true;
  SimulationOptions both = moved;
  both.hand_acceleration_sigma = 0.5;
  SimulatedTruth tw, tm, tb;
  Simulate(white, 13, &tw);
  Simulate(moved, 13, &tm);
  Simulate(both, 13, &tb);
  double largest = 0.0;
  for (std::size_t k = 0; k < tb.nav_acceleration.size(); ++k) {
    const Eigen::Vector3d sum = tw.nav_acceleration[k] + tm.nav_acceleration[k];
    EXPECT_LT((tb.nav_acceleration[k] - sum).norm(), 1e-14) << k;
    largest = std::max(largest, tm.nav_acceleration[k].norm());
  }
  EXPECT_GT(largest, 0.5);  // the translation is there (up to 4 A w^2 = 6.7 m/s^2)
}

// White hand acceleration N(0, s^2 I), s = 0.5, on the N = 6000 moving
// samples of five poster profiles: N C_ii / s^2 ~ chi2(N), so each variance
// is within 4 s.d. sqrt(2 / N) = 7.3 % of s^2; each covariance N C_ij / s^2
// has s.d. sqrt(N): |C_ij| < 4 s^2 / sqrt(N). Zero on the rest samples.
TEST(HandheldSimulator, WhiteAccelerationHasItsCovarianceOnMovingSamplesOnly) {
  SimulationOptions o = Poster(5);
  o.hand_acceleration_sigma = 0.5;
  SimulatedTruth truth;
  Simulate(o, 21, &truth);
  const std::vector<bool> moving = Moving(o);
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  int n = 0;
  for (std::size_t k = 0; k < moving.size(); ++k) {
    const Eigen::Vector3d& a = truth.nav_acceleration[k];
    if (!moving[k]) {
      EXPECT_EQ(a, Eigen::Vector3d::Zero()) << k;
      continue;
    }
    C += a * a.transpose();
    ++n;
  }
  ASSERT_EQ(n, 6000);
  C /= n;
  const double s2 = 0.25;
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(C(i, i), s2, 4.0 * s2 * std::sqrt(2.0 / n));
    for (int j = 0; j < i; ++j) EXPECT_NEAR(C(i, j), 0.0, 4.0 * s2 / std::sqrt(n));
  }
}

// outliers.where: moving: of the N = 6000 moving samples, Binomial(N, 0.05)
// get a spike (mean 300, s.d. sqrt(N 0.05 0.95) = 16.9; 4 s.d. either way);
// no rest sample changes and the spikes are not in the truth's acceleration.
TEST(HandheldSimulator, SpikesInMotionHitTheirShareOfMovingSamplesOnly) {
  const SimulationOptions plain = Poster(5);
  SimulationOptions spiked = plain;
  spiked.outlier_fraction = 0.05;
  spiked.outlier_sigma = 5.0;
  spiked.outliers_moving_only = true;
  SimulatedTruth truth;
  const Sequence a = Simulate(plain, 31, nullptr), b = Simulate(spiked, 31, &truth);
  const std::vector<bool> moving = Moving(plain);
  int hit = 0, n = 0;
  for (int k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a.gyro[k], b.gyro[k]);
    EXPECT_EQ(truth.nav_acceleration[k], Eigen::Vector3d::Zero());
    if (!moving[k]) {
      EXPECT_EQ(a.acc[k], b.acc[k]) << k;
      continue;
    }
    ++n;
    hit += a.acc[k] != b.acc[k];
  }
  ASSERT_EQ(n, 6000);
  EXPECT_NEAR(hit, 0.05 * n, 4.0 * std::sqrt(n * 0.05 * 0.95));
}

// The translation's acceleration in the truth is the second derivative of its
// position: the central second difference at the sample spacing h = 0.01 s
// differs from a = p" by at most h^2/12 max|p""| (Taylor, p"" the fourth
// derivative), and |p""| <= 40 A w^4 (sin^4 x = 3/8 - cos 2x / 2 + cos 4x / 8:
// 8 + 32), with A <= 0.3 m, w = pi n / T <= 3 pi / 4: 3.1e-3 m/s^2, plus the
// rounding of the difference (4 x 1e-16 x 0.3 / h^2 = 1e-11). The bound also
// holds across a turn's ends, where p has continuous derivatives up to the
// third. The largest difference is printed (2.5e-3 over seeds 1-3).
TEST(HandheldSimulator, TranslationAccelerationIsTheSecondDifferenceOfItsPosition) {
  SimulationOptions o = Poster(1);
  o.translation = true;
  const double h = 1.0 / o.sample_rate_hz, w = M_PI * 3.0 / 4.0;
  const double bound = h * h / 12.0 * 40.0 * 0.3 * std::pow(w, 4) + 1e-11;
  double worst = 0.0, largest_p = 0.0;
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    SimulatedTruth t;
    Simulate(o, seed, &t);
    const std::vector<Eigen::Vector3d>& p = t.nav_position;
    ASSERT_EQ(p.size(), t.nav_acceleration.size());
    for (std::size_t k = 1; k + 1 < p.size(); ++k) {
      const Eigen::Vector3d second = (p[k + 1] - 2.0 * p[k] + p[k - 1]) / (h * h);
      const double e = (second - t.nav_acceleration[k]).cwiseAbs().maxCoeff();
      EXPECT_LT(e, bound) << seed << " " << k;
      worst = std::max(worst, e);
      largest_p = std::max(largest_p, p[k].norm());
    }
  }
  std::printf("largest |second difference - a|: %.3g m/s^2 (bound %.3g); largest |p| %.3f m\n",
              worst,
              bound,
              largest_p);
  EXPECT_LE(largest_p, 0.3);  // within the amplitude range's top
}

// At rest the hand is still: at every rest sample the translation's position
// and acceleration are zero, and its velocity (central difference) is below
// A w^4 h^3 / 2 = 4.6e-6 m/s (|p| <= A (w h)^4 one sample into a turn; a path
// whose acceleration did not vanish at the ends, A sin^2, would give
// A w^2 h / 2 = 8e-3). The path's own velocity and acceleration vanish at
// t = 0 and t = T to rounding (sin(pi n) ~ 1e-16 n).
TEST(HandheldSimulator, TranslationIsStillAtEveryRestSample) {
  SimulationOptions o = Poster(2);
  o.translation = true;
  SimulatedTruth t;
  Simulate(o, 5, &t);
  const std::vector<bool> moving = Moving(o);
  const double h = 1.0 / o.sample_rate_hz, w = M_PI * 3.0 / 4.0;
  const std::vector<Eigen::Vector3d>& p = t.nav_position;
  int rests = 0;
  for (std::size_t k = 1; k + 1 < p.size(); ++k) {
    if (moving[k]) continue;
    ++rests;
    EXPECT_EQ(p[k], Eigen::Vector3d::Zero()) << k;
    EXPECT_EQ(t.nav_acceleration[k], Eigen::Vector3d::Zero()) << k;
    EXPECT_LT(((p[k + 1] - p[k - 1]) / (2.0 * h)).norm(), 0.3 * std::pow(w, 4) * h * h * h / 2.0)
        << k;
  }
  EXPECT_EQ(rests, 2 * 400 - 2);  // every rest sample but the first and the last
  for (int n = 1; n <= 3; ++n) {
    TranslationPath path;
    path.displacement = Eigen::Vector3d(0.3, -0.2, 0.1);
    path.cycles = n;
    path.duration_s = 4.0;
    for (double at : {0.0, 4.0}) {
      Eigen::Vector3d pos, vel, acc;
      path.At(at, &pos, &vel, &acc);
      EXPECT_LT(pos.norm() + vel.norm() + acc.norm(), 1e-12) << n << " " << at;
    }
    // n excursions: |p| reaches A at the middle of the first, w t = pi / 2.
    Eigen::Vector3d pos;
    path.At(4.0 * 0.5 / n, &pos, nullptr, nullptr);
    EXPECT_NEAR(pos.norm(), path.displacement.norm(), 1e-12);
  }
}

// The shipped configs/handheld/*.yaml simulate what their comments say: the
// poster's protocol with a 3 s first rest and 2 s rests (2100 samples at
// 100 Hz) and each one hand-held motion, the others off.
TEST(HandheldSimulator, ShippedConfigsSimulateWhatTheySay) {
  struct Expected {
    const char* name;
    double white, fraction;
    bool moving_only, translation;
  };
  for (const Expected& e : {Expected{"white", 0.5, 0.0, false, false},
                            Expected{"spikes", 0.0, 0.01, true, false},
                            Expected{"translation", 0.0, 0.0, false, true}}) {
    const ConfigNode c = ConfigNode::LoadFile(std::string("configs/handheld/") + e.name + ".yaml");
    const SimulationOptions o = ParseSimulationOptions(c.Section("simulation"), 9.81);
    c.ThrowIfErrors();
    EXPECT_EQ(Moving(o).size(), 2100u) << e.name;
    EXPECT_EQ(o.profile.front().duration_s, 3.0) << e.name;
    EXPECT_EQ(o.hand_acceleration_sigma, e.white) << e.name;
    EXPECT_EQ(o.outlier_fraction, e.fraction) << e.name;
    EXPECT_EQ(o.outliers_moving_only, e.moving_only) << e.name;
    EXPECT_EQ(o.translation, e.translation) << e.name;
    EXPECT_EQ(o.translation_amplitude_m, Eigen::Vector2d(0.1, 0.3)) << e.name;
    EXPECT_EQ(o.translation_cycles_max, 3) << e.name;
    EXPECT_EQ(c.Section("model").GetString("free", ""), "auto") << e.name;
  }
}

// Parses `simulation:` from YAML text; returns the error text ("" if none).
std::string ParseError(const std::string& yaml, SimulationOptions* out = nullptr) {
  const ConfigNode root = ConfigNode::LoadString(yaml, "t.yaml");
  try {
    const SimulationOptions o = ParseSimulationOptions(root.Section("simulation"), 9.81);
    root.Finish();
    if (out) *out = o;
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(HandheldSimulator, ConfigKeys) {
  SimulationOptions o;
  ASSERT_EQ(ParseError("simulation: {hand_acceleration_sigma: 0.5, outliers: {where: moving},"
                       " translation: {amplitude_m: [0.2, 0.4], cycles: [2, 5]}}",
                       &o),
            "");
  EXPECT_EQ(o.hand_acceleration_sigma, 0.5);
  EXPECT_TRUE(o.outliers_moving_only);
  EXPECT_TRUE(o.translation);
  EXPECT_EQ(o.translation_amplitude_m, Eigen::Vector2d(0.2, 0.4));
  EXPECT_EQ(o.translation_cycles_min, 2);
  EXPECT_EQ(o.translation_cycles_max, 5);
  ASSERT_EQ(ParseError("simulation: {translation: {}}", &o), "");  // the defaults
  EXPECT_TRUE(o.translation);
  EXPECT_EQ(o.translation_amplitude_m, Eigen::Vector2d(0.1, 0.3));
  ASSERT_EQ(ParseError("simulation: {outliers: {fraction: 0.1}}", &o), "");
  EXPECT_FALSE(o.outliers_moving_only);
  EXPECT_FALSE(o.translation);
  EXPECT_EQ(o.hand_acceleration_sigma, 0.0);
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"hand_acceleration_sigma: -0.1", "simulation.hand_acceleration_sigma"},
      {"outliers: {where: sometimes}", "simulation.outliers.where"},
      {"translation: {amplitude_m: [0.1, 0.6]}", "simulation.translation.amplitude_m"},
      {"translation: {amplitude_m: [-0.1, 0.2]}", "simulation.translation.amplitude_m"},
      {"translation: {amplitude_m: [0.3, 0.1]}", "simulation.translation.amplitude_m"},
      {"translation: {amplitude_m: 0.2}", "simulation.translation.amplitude_m"},
      {"translation: {cycles: [0, 2]}", "simulation.translation.cycles"},
      {"translation: {cycles: [1.5, 2]}", "simulation.translation.cycles"},
      {"translation: {cycles: [3, 1]}", "simulation.translation.cycles"},
      {"translation: {amplitude: [0.1, 0.2]}", "simulation.translation.amplitude"}};
  for (const auto& [yaml, key] : bad) {
    const std::string e = ParseError("simulation: {" + yaml + "}");
    EXPECT_NE(e.find("'" + key + "'"), std::string::npos) << yaml << " -> " << e;
  }
}

}  // namespace
}  // namespace accgyro
}  // namespace pemcal
