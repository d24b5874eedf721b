// Monte Carlo of the default configuration's model selection (model.free:
// auto) on the poster's protocol done by hand: a 3 s rest, one smooth 360 deg
// turn of 4 s about each body axis with 2 s rests, 100 Hz, random noise
// levels (sigma_a in 0.01-0.05 m/s^2, sigma_g in 0.002-0.01 rad/s), a random
// truth (D = I + 0.03 N(0,1), b_a = 0.2 N(0,1) m/s^2) and, in the lever-arm
// condition, the accelerometer 0.1 m from the centre of rotation in a random
// direction. Every turn is 360 deg, so each rest sees the same pose: all the
// information about D is in the turns, where the lever arm acts.
//
// Checked against the root-mean Cramer-Rao bound of the model the selection
// chose (its Fisher information at the truth, per run, averaged) and against
// the gravity-only plain model (configs/accgyro_sim.yaml) on the same logs.
// Measured (100 runs each, these seeds):
//   clean logs:     D 1.02x, b_a 1.13x the bound (plain: 1.00x, 1.02x); the
//                   selection keeps the plain model in 99 runs, and the one
//                   false lever arm (the test's 0.1 % level) costs b_a 13 %;
//   lever-arm logs: D 1.07x, b_a 1.21x the bound of the model with r free,
//                   r free in every run, RMS z-score of r 1.19; the plain
//                   model is 71x and 191x its bound.
// With 360 deg turns the rests all see one pose, so b_a is learnt in the
// turns, where the centripetal term w x (w x r) is an offset that grows with
// w^2: r and b_a share that information, and the bound with r free is 2.3x
// (b_a) and 1.3x (D) the clean one. No estimator of the r-free model beats
// it; the RMSE against the clean logs' is therefore 1.3x (D) and 2.4x (b_a).
// The assertions hold the measured figures with room for the RMSE's own
// sampling error (some 5 % from 100 runs).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>

#include <gtest/gtest.h>

#include "apps/pemcal/commands.h"
#include "framework/statistics.h"
#include "optimizers/frozen_weights.h"
#include "optimizers/gauss_newton.h"
#include "optimizers/model_selection.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

using accgyro::SimulationOptions;

SimulationOptions HandTurns(std::uint64_t seed, double lever_arm_m) {
  std::mt19937_64 rng(seed * 7919 + 13);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  SimulationOptions o;
  o.smooth_turns = true;
  o.profile = {{3.0, -1, 0.0}, {4.0, 0, 2 * M_PI}, {2.0, -1, 0.0}, {4.0, 1, 2 * M_PI},
               {2.0, -1, 0.0}, {4.0, 2, 2 * M_PI}, {2.0, -1, 0.0}};
  o.acc_sigma = 0.01 + 0.04 * uniform(rng);
  o.gyro_sigma = 0.002 + 0.008 * uniform(rng);
  o.gain = Eigen::Matrix3d::Identity();
  for (int i = 0; i < 9; ++i) o.gain.data()[i] += 0.03 * normal(rng);
  for (int i = 0; i < 3; ++i) o.acc_bias[i] = 0.2 * normal(rng);
  o.gyro_bias = Eigen::Vector3d(0.01, -0.02, 0.015);
  Eigen::Vector3d dir;
  for (int i = 0; i < 3; ++i) dir[i] = normal(rng);
  o.lever_arm = lever_arm_m * dir.normalized();
  return o;
}

std::unique_ptr<ModelConfig> Parse(const std::string& model_yaml) {
  const ConfigNode cfg = ConfigNode::LoadString("model: " + model_yaml + "\n", "study.yaml");
  const ConfigNode model = cfg.Section("model");
  model.GetString("name", "");
  auto config = Models().Create("accgyro")->ParseCalibration(model);
  cfg.Finish();
  return config;
}

struct RunResult {
  Eigen::VectorXd error;  ///< D (row-major) then b_a
  Eigen::VectorXd bound;  ///< variances of the same entries from the chosen model's Fisher
  std::vector<std::string> free;
  Eigen::Vector3d r_z = Eigen::Vector3d::Zero();  ///< (r - r_true) / se(r)
  bool r_free = false;
};

// Problems of `config` on `log` with other free blocks (plugin and config
// must outlive it).
SelectionProblemFactory FactoryFor(const ModelPlugin& plugin, const ModelConfig& config,
                                   std::shared_ptr<const Sequence> log) {
  return [&plugin, &config, log](const std::vector<std::string>& free, const Eigen::VectorXd* from,
                                 Eigen::VectorXd* start) {
    return plugin.CreateProblem(*plugin.WithFreeBlocks(config, free, from, start), log);
  };
}

// The selection of `config`'s plan on a log, one thread, Gauss-Newton.
SelectionResult Select(const ModelPlugin& plugin, const ModelConfig& config,
                       const std::shared_ptr<const Sequence>& log) {
  GaussNewtonOptimizer optimizer;
  return SelectModel(plugin.Selection(config), FactoryFor(plugin, config, log), optimizer,
                     DerivativeMethod::kAutoDiff, 1, nullptr, nullptr);
}

RunResult RunOne(const SimulationOptions& sim, std::uint64_t seed, const ModelConfig& config) {
  const auto plugin = Models().Create("accgyro");
  accgyro::SimulatedTruth truth;
  auto log = std::make_shared<const Sequence>(accgyro::Simulate(sim, seed, &truth));
  GaussNewtonOptimizer optimizer;
  std::vector<std::string> free;
  Eigen::VectorXd theta;
  const SelectionPlan plan = plugin->Selection(config);
  if (plan.enabled) {
    const SelectionResult sel = Select(*plugin, config, log);
    EXPECT_TRUE(sel.base_converged);
    free = sel.free;
    theta = sel.theta;
  } else {
    const auto problem = plugin->CreateProblem(config, log);
    Eigen::VectorXd x = problem->layout().FreeValues();
    const FrozenWeightsSummary s = MinimizeWithFrozenWeights(
        *problem, optimizer, *problem->MakeObjective(DerivativeMethod::kAutoDiff), &x, nullptr);
    EXPECT_TRUE(s.summary.IsConverged()) << s.summary.BriefReport();
    theta = problem->layout().Expand(x);
    for (const auto& b : problem->layout().blocks()) {
      if (b.free) free.push_back(b.name);
    }
  }
  // The chosen model's problem started at the truth, for its Fisher bound.
  Eigen::VectorXd truth_theta = accgyro::PackTheta(
      truth.gain, truth.acc_bias, truth.gyro_bias,
      Eigen::Matrix3d::Identity() * sim.acc_sigma * sim.acc_sigma,
      Eigen::Matrix3d::Identity() * sim.gyro_sigma * sim.gyro_sigma);
  truth_theta.segment<3>(accgyro::kLeverArmOffset) = sim.lever_arm;
  bool g_free = false;
  for (const auto& b : free) g_free = g_free || b == "gyroscope.gain_misalignment";
  Eigen::VectorXd start;
  const auto bound_problem = FactoryFor(*plugin, config, log)(free, &truth_theta, &start);
  const ParameterLayout& layout = bound_problem->layout();
  double v;
  Eigen::VectorXd g;
  Eigen::MatrixXd F;
  EXPECT_TRUE(bound_problem->MakeObjective(DerivativeMethod::kAutoDiff)
                  ->Evaluate(layout.FreeValues(start), &v, &g, &F));
  const Eigen::MatrixXd C = F.inverse();
  RunResult out;
  out.free = free;
  out.error.resize(12);
  out.bound.resize(12);
  // With G free D is upper triangular (the gauge): its error is taken in
  // that gauge, against the truth moved into it.
  const Eigen::VectorXd ref = g_free ? accgyro::ToUpperTriangularGauge(truth_theta) : truth_theta;
  const std::vector<std::string> names = layout.FreeEntryNames();
  for (int i = 0; i < 12; ++i) {
    const int offset = i < 9 ? accgyro::kGainOffset + i : accgyro::kAccBiasOffset + i - 9;
    out.error[i] = theta[offset] - ref[offset];
    out.bound[i] = 0.0;
  }
  int j = 0;
  for (const auto& b : layout.blocks()) {
    if (!b.free) continue;
    for (int e = 0; e < b.size(); ++e) {
      if (!b.IsEntryFree(e)) continue;
      if (b.name == "accelerometer.gain_misalignment") out.bound[e] = C(j, j);
      if (b.name == "accelerometer.bias") out.bound[9 + e] = C(j, j);
      if (b.name == "accelerometer.lever_arm") {
        out.r_free = true;
        out.r_z[e] = (theta[accgyro::kLeverArmOffset + e] - ref[accgyro::kLeverArmOffset + e]) /
                     std::sqrt(C(j, j));
      }
      ++j;
    }
  }
  return out;
}

struct Study {
  double rmse_D = 0, rmse_b = 0, bound_D = 0, bound_b = 0, r_z_rms = 0;
  int r_selected = 0, runs = 0;
  std::map<std::string, int> chosen;
};

Study RunStudy(double lever_arm_m, const ModelConfig& config, int runs,
               SimulationOptions (*protocol)(std::uint64_t, double) = HandTurns) {
  Study s;
  double eD = 0, eb = 0, bD = 0, bb = 0, z = 0;
  int nD = 0, nb = 0;
  for (int m = 0; m < runs; ++m) {
    const std::uint64_t seed = 4000 + m;
    const RunResult r = RunOne(protocol(seed, lever_arm_m), seed, config);
    for (int i = 0; i < 12; ++i) {
      if (r.bound[i] == 0.0) continue;  // a gauge-fixed entry
      (i < 9 ? eD : eb) += r.error[i] * r.error[i];
      (i < 9 ? bD : bb) += r.bound[i];
      ++(i < 9 ? nD : nb);
    }
    if (r.r_free) {
      ++s.r_selected;
      z += r.r_z.squaredNorm() / 3.0;
    }
    for (const auto& b : r.free) ++s.chosen[b];
  }
  s.runs = runs;
  s.rmse_D = std::sqrt(eD / nD);
  s.rmse_b = std::sqrt(eb / nb);
  s.bound_D = std::sqrt(bD / nD);
  s.bound_b = std::sqrt(bb / nb);
  s.r_z_rms = s.r_selected ? std::sqrt(z / s.r_selected) : 0.0;
  return s;
}

void Print(const char* name, const Study& s) {
  std::printf("%-28s RMSE D %.5f (bound %.5f, %.2fx)  b_a %.5f m/s^2 (bound %.5f, %.2fx)", name,
              s.rmse_D, s.bound_D, s.rmse_D / s.bound_D, s.rmse_b, s.bound_b, s.rmse_b / s.bound_b);
  if (s.r_selected) std::printf("  r free in %d runs, RMS z %.2f", s.r_selected, s.r_z_rms);
  std::printf("\n   chosen:");
  for (const auto& [b, n] : s.chosen) std::printf(" %s %d/%d;", b.c_str(), n, s.runs);
  std::printf("\n");
}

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
  const auto plain = Parse("{name: accgyro, free: [accelerometer.gain_misalignment, "
                           "accelerometer.bias]}");
  const Study clean_auto = RunStudy(0.0, *automatic, runs);
  Print("clean, free: auto", clean_auto);
  const Study clean_plain = RunStudy(0.0, *plain, runs);
  Print("clean, plain", clean_plain);
  const Study lever_auto = RunStudy(0.1, *automatic, runs);
  Print("lever arm 0.1 m, free: auto", lever_auto);
  const Study lever_plain = RunStudy(0.1, *plain, runs);
  Print("lever arm 0.1 m, plain", lever_plain);

  EXPECT_LT(clean_auto.rmse_D, 1.15 * clean_auto.bound_D);
  EXPECT_LT(clean_auto.rmse_b, 1.2 * clean_auto.bound_b);
  // No worse than the plain model (configs/accgyro_sim.yaml) on the same
  // logs, within 5 %: one spurious lever arm costs the b_a RMSE about 13 %
  // (seen at the quantile alone: 1 run of 100, 1.13x), so this allows none.
  EXPECT_LT(clean_auto.rmse_D, 1.05 * clean_plain.rmse_D);
  EXPECT_LT(clean_auto.rmse_b, 1.05 * clean_plain.rmse_b);
  EXPECT_LE(clean_auto.r_selected, 1);
  EXPECT_LT(lever_auto.rmse_D, 1.25 * lever_auto.bound_D);
  EXPECT_LT(lever_auto.rmse_b, 1.3 * lever_auto.bound_b);
  EXPECT_EQ(lever_auto.r_selected, runs);
  EXPECT_LT(lever_auto.r_z_rms, 1.3);
  std::printf("lever-arm logs against the clean ones: RMSE D %.2fx, b_a %.2fx; bounds %.2fx, "
              "%.2fx\n", lever_auto.rmse_D / clean_auto.rmse_D, lever_auto.rmse_b / clean_auto.rmse_b,
              lever_auto.bound_D / clean_auto.bound_D, lever_auto.bound_b / clean_auto.bound_b);
  // The mirror: without the lever arm in the model these logs are far off.
  EXPECT_GT(lever_plain.rmse_D, 5.0 * lever_auto.rmse_D);
}

// The hand-held protocol of the robust Monte Carlo (tests/models/
// accgyro_robust_test.cc: 13 smooth 90 deg turns whose rests see gravity
// along +-x, +-y, +-z, MEMS-like noise, a 0.1 m lever arm): there the
// information on D and b_a is in the rests, and the robust config
// (Student-t weights and motion inflation) reaches its clean accuracy. The
// default config must do as well on the same logs: measured over 30 runs,
// D 0.83x and b_a 0.89x the robust config's RMSE (0.00010 / 0.00050 m/s^2,
// 1.07x the bound of the chosen model, against 0.00012 / 0.00056).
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
  std::printf("90 deg turns, robust config RMSE D %.5f, b_a %.5f m/s^2\n", r.rmse_D, r.rmse_b);
  EXPECT_LT(a.rmse_D, 1.1 * r.rmse_D);
  EXPECT_LT(a.rmse_b, 1.1 * r.rmse_b);
}

}  // namespace
}  // namespace pemcal
