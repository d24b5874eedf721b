// Monte Carlo of the default configuration's model selection (model.free:
// auto) on the poster's protocol done by hand: a 3 s rest, one smooth 360 deg
// turn of 4 s about each body axis with 2 s rests, 100 Hz, random noise
// levels (sigma_a in 0.01-0.05 m/s^2, sigma_g in 0.002-0.01 rad/s), a random
// truth (D = I + 0.03 N(0,1), b_a = 0.2 N(0,1) m/s^2) and, in the lever-arm
// condition, the accelerometer 0.1 m from the centre of rotation in a random
// direction. Every turn is 360 deg, so each rest sees the same pose: all the
// information about D is in the turns, where the lever arm acts.
//
// Checked against the root-mean Cramer-Rao bound of the model that generated
// the logs (its Fisher information at the truth, per run, averaged: D and
// b_a, with r on the lever-arm logs), whatever the selection chose, and
// against the gravity-only plain model (configs/accgyro_sim.yaml) on the
// same logs. Measured (100 runs each, these seeds):
//   clean logs:     the plain model in every run, D 1.00x, b_a 1.02x the
//                   bound, the plain model's estimates exactly;
//   lever-arm logs: D 1.09x, b_a 1.22x the bound, r free in every run (RMS
//                   z-score 1.16), b_g in 94, the tilt in 34; the plain
//                   model is 57x and 84x the bound.
// With 360 deg turns the rests all see one pose, so b_a is learnt in the
// turns, where the centripetal term w x (w x r) is an offset that grows with
// w^2: r and b_a share that information, and the bound with r free is 2.3x
// (b_a) and 1.3x (D) the clean one. No estimator of the r-free model beats
// it; the RMSE against the clean logs' is therefore 1.35x (D) and 2.8x (b_a).
// The block counts are asserted exactly; the ratios to the bound within the
// chi-square band of the run count (ExpectWithinChiSquareBand).
#include "tests/models/model_selection_study.h"

#include <gtest/gtest.h>

#include <map>
#include <string>

namespace pemcal {
namespace {

using selection_study::ExpectChosen;
using selection_study::ExpectWithinChiSquareBand;
using selection_study::HandTurns;
using selection_study::Parse;
using selection_study::Print;
using selection_study::RmseRatio;
using selection_study::RunOne;
using selection_study::RunResult;
using selection_study::RunStudy;
using selection_study::Select;
using selection_study::SimulationOptions;
using selection_study::Study;

// One log of each condition, short enough for the sanitizer suite (which
// leaves out the Monte Carlo studies and the real logs): the lever arm is
// kept where the log has one, with a z-score of a well-described estimate,
// and not where it has none.
TEST(ModelSelection, OneHandTurnLogKeepsTheLeverArmOnlyWhereThereIsOne) {
  const auto config = Parse("{name: accgyro, free: auto}");
  const RunResult lever = RunOne(HandTurns(4000, 0.1), 4000, *config);
  EXPECT_TRUE(lever.r_free);
  EXPECT_LT(lever.r_z.cwiseAbs().maxCoeff(), 4.0) << lever.r_z.transpose();
  const RunResult clean = RunOne(HandTurns(4001, 0.0), 4001, *config);
  EXPECT_FALSE(clean.r_free);
  for (int i = 0; i < 12; ++i) {
    EXPECT_LT(std::abs(clean.error[i]), 4.0 * std::sqrt(clean.bound[i]) + 1e-12) << "entry " << i;
  }
}

// The decision threshold is the larger of the chi-square quantile and BIC's
// penalty dof ln n, n the base filter's measurement samples; select.bic:
// false leaves the quantile alone.
TEST(ModelSelection, ThresholdIsTheQuantileOrBicPenaltyWhicheverIsLarger) {
  const auto plugin = Models().Create("accgyro");
  accgyro::SimulatedTruth truth;
  auto log =
      std::make_shared<const Sequence>(accgyro::Simulate(HandTurns(4002, 0.0), 4002, &truth));
  for (const bool bic : {true, false}) {
    const auto config = Parse(bic ? "{name: accgyro, free: auto}"
                                  : "{name: accgyro, free: auto, select: {bic: false}}");
    const SelectionPlan plan = plugin->Selection(*config);
    ASSERT_EQ(plan.bic, bic);
    const SelectionResult sel = Select(*plugin, *config, log);
    ASSERT_TRUE(sel.base_converged);
    ASSERT_FALSE(sel.steps.empty());
    // Every sample of this log is an accelerometer update.
    EXPECT_EQ(sel.samples, bic ? static_cast<long>(log->size()) : 0L);
    for (const SelectionStep& s : sel.steps) {
      ASSERT_GT(s.dof, 0) << s.candidate;
      EXPECT_DOUBLE_EQ(s.chi2_quantile, ChiSquareQuantile(plan.level, s.dof)) << s.candidate;
      const double penalty = bic ? s.dof * std::log(static_cast<double>(log->size())) : 0.0;
      EXPECT_NEAR(s.bic_penalty, penalty, 1e-9 * (1.0 + penalty)) << s.candidate;
      EXPECT_DOUBLE_EQ(s.threshold, std::max(s.chi2_quantile, s.bic_penalty)) << s.candidate;
    }
    // At 2,100 samples the penalty is the larger from 2 dof on (ln 2100 = 7.65
    // against chi2_2 / 2 = 6.91); for 1 dof only above 50,000 samples.
    if (bic) {
      for (const SelectionStep& s : sel.steps) {
        if (s.dof >= 2) {
          EXPECT_GT(s.threshold, s.chi2_quantile) << s.candidate;
        } else {
          EXPECT_EQ(s.threshold, s.chi2_quantile) << s.candidate;
        }
      }
    }
  }
}

TEST(ModelSelectionMonteCarlo, HandTurnsWithAndWithoutALeverArm) {
  const int runs = 100;
  const auto automatic = Parse("{name: accgyro, free: auto}");
  const auto plain = Parse(
      "{name: accgyro, free: [accelerometer.gain_misalignment, "
      "accelerometer.bias]}");
  const Study clean_auto = RunStudy(0.0, *automatic, runs);
  Print("clean, free: auto", clean_auto);
  const Study clean_plain = RunStudy(0.0, *plain, runs);
  Print("clean, plain", clean_plain);
  const Study lever_auto = RunStudy(0.1, *automatic, runs);
  Print("lever arm 0.1 m, free: auto", lever_auto);
  const Study lever_plain = RunStudy(0.1, *plain, runs);
  Print("lever arm 0.1 m, plain", lever_plain);

  // The blocks chosen, run by run (these seeds): the plain model on every
  // clean log; on the lever-arm logs r in every run, b_g in 94 and the tilt
  // in 34 (both truly off nominal: b_g is taken from the first rest, the
  // tilt from its mean), never G (the truth is I) nor the motion noise.
  ExpectChosen(clean_auto, {}, "clean");
  ExpectChosen(lever_auto,
               {{"accelerometer.lever_arm", 100}, {"gyroscope.bias", 94}, {"initial_tilt", 34}},
               "lever arm");
  // Against the Cramer-Rao bound of the model that generated the logs (D
  // and b_a, with r on the lever-arm logs), whatever the selection chose:
  // on the clean logs it is that model, so the ratio is 1 within the band
  // (measured 1.00, 1.04); on the lever-arm logs the selection's estimate is
  // measured at 1.18 (D) and 1.48 (b_a) of it, the band put around those: b_g
  // and the tilt, freed in some runs, and the slopes' correlated errors cost
  // it that.
  ExpectWithinChiSquareBand(clean_auto, 0, 1.0, "clean D");
  ExpectWithinChiSquareBand(clean_auto, 1, 1.0, "clean b_a");
  ExpectWithinChiSquareBand(lever_auto, 0, 1.18, "lever arm D");
  ExpectWithinChiSquareBand(lever_auto, 1, 1.48, "lever arm b_a");
  // Identical to the plain model (configs/accgyro_sim.yaml) on the clean
  // logs: the same blocks in every run, hence the same estimates.
  EXPECT_NEAR(clean_auto.rmse[0], clean_plain.rmse[0], 1e-9);
  EXPECT_NEAR(clean_auto.rmse[1], clean_plain.rmse[1], 1e-9);
  EXPECT_LT(lever_auto.r_z_rms, 1.3);
  std::printf(
      "lever-arm logs against the clean ones: RMSE D %.2fx, b_a %.2fx; bounds %.2fx, "
      "%.2fx\n",
      lever_auto.rmse[0] / clean_auto.rmse[0],
      lever_auto.rmse[1] / clean_auto.rmse[1],
      lever_auto.bound[0] / clean_auto.bound[0],
      lever_auto.bound[1] / clean_auto.bound[1]);
  // The mirror: without the lever arm in the model these logs are far off.
  EXPECT_GT(lever_plain.rmse[0], 5.0 * lever_auto.rmse[0]);
}

// The hand-held protocol of the robust Monte Carlo (tests/models/
// accgyro_robust_test.cc: 13 smooth 90 deg turns whose rests see gravity
// along +-x, +-y, +-z, MEMS-like noise, a 0.1 m lever arm): there the
// information on D and b_a is in the rests, and the robust config
// (Student-t weights and motion inflation) reaches its clean accuracy. The
// default config must do better on the same logs: measured over 30 runs,
// D 0.84x and b_a 0.84x the robust config's RMSE (0.00010 / 0.00047 m/s^2,
// 1.07x and 1.02x the bound, against 0.00012 / 0.00056).
SimulationOptions NinetyDegreeTurns(std::uint64_t seed, double lever_arm_m) {
  SimulationOptions o = testing::HandHeldSimulation(lever_arm_m, 0.0);
  std::mt19937_64 rng(seed * 104729 + 7);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (int i = 0; i < 9; ++i) o.gain.data()[i] += 0.01 * normal(rng);
  return o;
}

TEST(ModelSelectionMonteCarlo, NinetyDegreeHandTurnsNoWorseThanTheRobustConfig) {
  const int runs = 30;
  const auto automatic = Parse("{name: accgyro, free: auto}");
  const auto robust = Parse(
      "{name: accgyro, free: [accelerometer.gain_misalignment, accelerometer.bias], "
      "motion_accel_sigma: 1.0, robust: {loss: student_t}}");
  const Study a = RunStudy(0.1, *automatic, runs, NinetyDegreeTurns);
  Print("90 deg turns, free: auto", a);
  const Study r = RunStudy(0.1, *robust, runs, NinetyDegreeTurns);
  std::printf("90 deg turns, robust config RMSE D %.5f, b_a %.5f m/s^2\n", r.rmse[0], r.rmse[1]);
  // r and the tilt in every run, b_g in 1, never G nor the motion noise.
  ExpectChosen(a,
               {{"accelerometer.lever_arm", 30}, {"initial_tilt", 30}, {"gyroscope.bias", 1}},
               "90 deg turns");
  ExpectWithinChiSquareBand(a, 0, 1.0, "90 deg D");
  ExpectWithinChiSquareBand(a, 1, 1.0, "90 deg b_a");
  // Better than the robust config on the same logs: the RMSE ratio (measured
  // 0.84 for D, jackknife s.e. 0.033 over the 30 runs; 0.84 for b_a, s.e.
  // 0.055) is below 1 by more than 2.5 standard errors (one-sided 0.6 %).
  for (int k = 0; k < 2; ++k) {
    const auto [ratio, se] = RmseRatio(a, r, k);
    std::printf("RMSE %s against the robust config: %.3f (jackknife s.e. %.3f)\n",
                k ? "b_a" : "D",
                ratio,
                se);
    EXPECT_LT(ratio + 2.5 * se, 1.0) << (k ? "b_a" : "D");
  }
}

}  // namespace
}  // namespace pemcal
