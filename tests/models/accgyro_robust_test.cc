// Robust estimation on hand-held-like logs: the robust weights and the
// calibrated motion detector, and a Monte Carlo showing that the robust
// variants stay near their clean-data accuracy where the plain Gaussian one
// does not (weights' formulas, simulator: accgyro_robust_simulator_test.cc;
// knocks in the rests: accgyro_knocks_test.cc).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "framework/autodiff_objective.h"
#include "framework/robust.h"
#include "models/accgyro/accgyro_plugin.h"
#include "models/accgyro/accgyro_simulator.h"
#include "models/register_models.h"
#include "optimizers/frozen_weights.h"
#include "optimizers/gauss_newton.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

using accgyro::AccGyroConfig;
using accgyro::ProfileSegment;
using accgyro::SimulationOptions;

// The hand-held protocol of the test utilities (tests/test_utils/test_utils.h).
SimulationOptions HandHeld(double lever_arm_m, double outlier_fraction) {
  return testing::HandHeldSimulation(lever_arm_m, outlier_fraction);
}

AccGyroConfig Gaussian() {
  AccGyroConfig c;
  c.stationary.window_s = 0.5;
  return c;
}

AccGyroConfig Robust(RobustLoss loss) {
  AccGyroConfig c = Gaussian();
  c.motion_accel_sigma = 1.0;
  c.calibrated_motion_detector = true;
  c.robust.loss = loss;
  return c;
}

struct Fit {
  Eigen::Matrix3d D;
  Eigen::Vector3d b_a;
  Eigen::VectorXd theta;
  std::shared_ptr<accgyro::AccGyroFilter> filter;
  FrozenWeightsSummary summary;
};

Fit Calibrate(const SimulationOptions& sim,
              std::uint64_t seed,
              const AccGyroConfig& config,
              accgyro::SimulatedTruth* truth) {
  auto log = std::make_shared<const Sequence>(accgyro::Simulate(sim, seed, truth));
  AccGyroConfig c = config;
  c.gravity = sim.gravity;
  ModelRegistry registry("model");
  RegisterBuiltinModels(&registry);
  const std::unique_ptr<ModelPlugin> plugin = registry.Create("accgyro");
  std::unique_ptr<CalibrationProblem> problem = plugin->CreateProblem(c, log);
  const std::unique_ptr<Objective> objective = problem->MakeObjective(DerivativeMethod::kAutoDiff);
  Eigen::VectorXd x = problem->layout().FreeValues();
  Fit fit;
  fit.summary =
      MinimizeWithFrozenWeights(*problem, GaussNewtonOptimizer(), *objective, &x, nullptr);
  EXPECT_EQ(fit.summary.summary.termination, TerminationType::kConverged)
      << fit.summary.summary.BriefReport();
  fit.theta = problem->layout().Expand(x);
  fit.D = accgyro::GainOf(fit.theta);
  fit.b_a = fit.theta.segment<3>(accgyro::kAccBiasOffset);
  return fit;
}

// Theta at the simulated truth of D and b_a, the rest estimates elsewhere.
Eigen::VectorXd TruthTheta(const accgyro::AccGyroSetup& setup, const accgyro::SimulatedTruth& t) {
  Eigen::VectorXd theta = setup.layout.values();
  const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> D = t.gain;
  theta.segment<9>(accgyro::kGainOffset) = Eigen::Map<const Eigen::Matrix<double, 9, 1>>(D.data());
  theta.segment<3>(accgyro::kAccBiasOffset) = t.acc_bias;
  return theta;
}

// The Student-t weights find the injected spikes: on a log with 3 % outliers
// of 100 sigma, at the truth, nearly every spiked sample gets weight below
// 1/2 and almost no clean sample does (a clean 3-vector has d2 > 10 with
// probability 2 %, and w < 1/2 needs d2 > 10 for nu = 4).
TEST(RobustWeights, StudentTSetsTheSpikesAside) {
  const SimulationOptions dirty = HandHeld(0.0, 0.03);
  SimulationOptions clean = dirty;
  clean.outlier_fraction = 0.0;
  accgyro::SimulatedTruth truth;
  const Sequence a = accgyro::Simulate(clean, 3, nullptr);
  auto log = std::make_shared<const Sequence>(accgyro::Simulate(dirty, 3, &truth));
  AccGyroConfig c = Robust(RobustLoss::kStudentT);
  c.motion_accel_sigma = 0.0;  // the weights alone
  c.gravity = dirty.gravity;
  accgyro::AccGyroSetup setup = accgyro::SetUpAccGyro(c, log);
  const Eigen::VectorXd theta = TruthTheta(setup, truth);
  // Twice: the second pass runs the filter with the spikes already set aside.
  accgyro::RefreezeAccGyro(c, theta, setup.filter.get());
  accgyro::RefreezeAccGyro(c, theta, setup.filter.get());
  const std::vector<double>& scale = setup.filter->noise_scale;
  const Sequence& b = *log;
  ASSERT_EQ(static_cast<int>(scale.size()), b.size());
  int spikes = 0, found = 0, clean_samples = 0, false_alarms = 0;
  for (int k = 1; k < b.size(); ++k) {
    const bool spike = (a.acc[k] - b.acc[k]).norm() > 0.5;  // 25 sigma
    const bool low = scale[k] > 2.0;
    spikes += spike;
    found += spike && low;
    clean_samples += !spike;
    false_alarms += !spike && low;
  }
  ASSERT_GT(spikes, 50);
  EXPECT_GT(found, 0.95 * spikes) << found << " of " << spikes;
  EXPECT_LT(false_alarms, 0.04 * clean_samples) << false_alarms << " of " << clean_samples;
}

// Where the filter cannot run (here a non-finite gain), the weights cannot be
// recomputed: the refreeze must say so (an infinite change, which stops the
// outer loop as not converged) and keep the old weights. It used to return a
// change of 0, which the outer loop read as "the weights converged".
TEST(RobustWeights, FailedRefreezeIsReportedAndKeepsTheWeights) {
  const SimulationOptions dirty = HandHeld(0.0, 0.03);
  accgyro::SimulatedTruth truth;
  auto log = std::make_shared<const Sequence>(accgyro::Simulate(dirty, 3, &truth));
  AccGyroConfig c = Robust(RobustLoss::kStudentT);
  c.motion_accel_sigma = 0.0;
  c.gravity = dirty.gravity;
  accgyro::AccGyroSetup setup = accgyro::SetUpAccGyro(c, log);
  Eigen::VectorXd theta = TruthTheta(setup, truth);
  ASSERT_TRUE(std::isfinite(accgyro::RefreezeAccGyro(c, theta, setup.filter.get())));
  const std::vector<double> before = setup.filter->noise_scale;
  theta[accgyro::kGainOffset] = std::nan("");
  EXPECT_EQ(accgyro::RefreezeAccGyro(c, theta, setup.filter.get()),
            std::numeric_limits<double>::infinity());
  EXPECT_EQ(setup.filter->noise_scale, before);
}

// The calibrated motion detector flags the turns and leaves the middle of the
// rests alone.
TEST(RobustWeights, CalibratedMotionDetectorFlagsTurnsNotRests) {
  const SimulationOptions sim = HandHeld(0.1, 0.0);
  accgyro::SimulatedTruth truth;
  auto log = std::make_shared<const Sequence>(accgyro::Simulate(sim, 5, &truth));
  AccGyroConfig c = Robust(RobustLoss::kGaussian);
  c.gravity = sim.gravity;
  accgyro::AccGyroSetup setup = accgyro::SetUpAccGyro(c, log);
  const Eigen::VectorXd theta = TruthTheta(setup, truth);
  const std::vector<char> mask = accgyro::MotionMask(c, *setup.filter, theta);
  // Walk the profile: turn samples must be flagged except the first and last
  // 5 % of the turn (rate below threshold), rest samples more than half a
  // window from a turn must not be.
  int k = 0, missed = 0, turn_samples = 0, wrong = 0, rest_samples = 0;
  const int half = 25 + 1;
  for (const ProfileSegment& seg : sim.profile) {
    const int steps = static_cast<int>(std::lround(seg.duration_s * sim.sample_rate_hz));
    for (int s = 0; s < steps; ++s, ++k) {
      if (seg.axis >= 0 && s > 0.05 * steps && s < 0.95 * steps) {
        ++turn_samples;
        missed += !mask[k];
      } else if (seg.axis < 0 && s > half && s < steps - half) {
        ++rest_samples;
        wrong += mask[k];
      }
    }
  }
  EXPECT_EQ(missed, 0) << "of " << turn_samples;
  EXPECT_EQ(wrong, 0) << "of " << rest_samples;
}

// Irregular sampling and a log in two parts: with every step's own T and
// each part filtered on its own (sharing the parameters), a noise-free log is
// recovered exactly. The same samples with the time stamps replaced by a
// regular grid (the mirror mistake: one nominal T for every step) are not.
Eigen::VectorXd FitNoiseFree(const Sequence& seq,
                             const accgyro::SimulatedTruth& truth,
                             const SimulationOptions& sim) {
  AccGyroConfig c = Gaussian();
  c.gravity = sim.gravity;
  // Integrate every step: a smooth turn starts at zero rate, so holding the
  // attitude over the detected rests would drop the first few samples of
  // slow rotation (about 1e-6 of error here) and blur what is tested.
  c.hold_attitude_at_rest = false;
  auto log = std::make_shared<const Sequence>(seq);
  accgyro::AccGyroSetup setup = accgyro::SetUpAccGyro(c, log);
  Eigen::VectorXd theta = setup.layout.values();
  const Eigen::VectorXd known = accgyro::PackTheta(truth.gain,
                                                   truth.acc_bias,
                                                   truth.gyro_bias,
                                                   Eigen::Matrix3d::Identity() * 1e-10,
                                                   Eigen::Matrix3d::Identity() * 1e-12);
  theta.segment(accgyro::kGyroBiasOffset, 3) = known.segment(accgyro::kGyroBiasOffset, 3);
  theta.segment(accgyro::kAccNoiseLogSdOffset, 12) =
      known.segment(accgyro::kAccNoiseLogSdOffset, 12);
  setup.layout.set_values(theta);
  auto cost = std::make_shared<accgyro::AccGyroCost>(setup.filter);
  AutoDiffObjective<accgyro::AccGyroCost> objective(cost, setup.layout);
  Eigen::VectorXd x = setup.layout.FreeValues();
  GaussNewtonOptions options;
  options.max_iterations = 30;
  const Summary summary = GaussNewtonOptimizer(options).Minimize(objective, &x);
  EXPECT_EQ(summary.termination, TerminationType::kConverged) << summary.BriefReport();
  EXPECT_EQ(static_cast<int>(setup.filter->parts.size()), static_cast<int>(seq.parts.size()));
  return x - setup.layout.FreeValues(known);
}

TEST(RobustRecordings, IrregularSamplingAndTimeJumpsAreRecoveredExactly) {
  SimulationOptions sim = HandHeld(0.0, 0.0);
  sim.acc_sigma = 0.0;
  sim.gyro_sigma = 0.0;
  sim.timing_jitter = 0.3;  // steps of 7-13 ms
  accgyro::SimulatedTruth truth;
  Sequence seq = accgyro::Simulate(sim, 11, &truth);
  // A 30 s jump in the middle of the rest after the sixth turn (22.5-24 s):
  // two parts, the second starting at rest.
  const int jump = static_cast<int>((3.0 + 5 * 3.5 + 1.5 + 1.0) * sim.sample_rate_hz);
  for (int k = jump; k < seq.size(); ++k) seq.t[k] += 30.0;
  seq.SplitParts(5.0);
  ASSERT_EQ(seq.parts.size(), 2u);
  const Eigen::VectorXd error = FitNoiseFree(seq, truth, sim);
  EXPECT_LT(error.cwiseAbs().maxCoeff(), 1e-7) << error.transpose();

  Sequence regular = seq;
  for (int k = 0; k < regular.size(); ++k) regular.t[k] = k / sim.sample_rate_hz;
  for (int k = jump; k < regular.size(); ++k) regular.t[k] += 30.0;
  regular.SplitParts(5.0);
  const Eigen::VectorXd wrong = FitNoiseFree(regular, truth, sim);
  EXPECT_GT(wrong.cwiseAbs().maxCoeff(), 1e-4) << wrong.transpose();
}

double Rmse(const std::vector<double>& squared_errors) {
  double sum = 0.0;
  for (double e : squared_errors) sum += e;
  return std::sqrt(sum / std::max<std::size_t>(1, squared_errors.size()));
}

struct McResult {
  double d_rmse = 0.0, b_rmse = 0.0;
};

McResult MonteCarlo(const SimulationOptions& sim, const AccGyroConfig& config, int runs) {
  std::vector<double> de, be;
  for (int r = 0; r < runs; ++r) {
    accgyro::SimulatedTruth truth;
    const Fit fit = Calibrate(sim, 1000 + r, config, &truth);
    for (int i = 0; i < 9; ++i) {
      const double e = fit.D.data()[i] - truth.gain.data()[i];
      de.push_back(e * e);
    }
    for (int i = 0; i < 3; ++i) {
      const double e = fit.b_a[i] - truth.acc_bias[i];
      be.push_back(e * e);
    }
  }
  return {Rmse(de), Rmse(be)};
}

int Runs() {
  const char* env = std::getenv("PEMCAL_ROBUST_MC_RUNS");
  return env ? std::max(1, std::atoi(env)) : 8;
}

// The robustness experiment (docs/model.md, "Robust estimation"): hand-held logs
// with a lever arm of 0.05-0.15 m and 1-5 % outliers. The robust variants
// (Student-t or Huber weights with the calibrated motion inflation) keep
// their RMSE of D within 2x and of b_a within 1.5x of their own clean-data
// RMSE in every condition (measured at 8 runs: D at most 1.5x (Student-t),
// 1.6x (Huber), b_a 1.1x; at 50 runs 1.5x and 1.1x for both); the plain
// Gaussian variant's grows past 2x with the 0.1 m lever arm and with outliers.
// 8 runs per cell by default (PEMCAL_ROBUST_MC_RUNS for more): the RMSE over
// 8 x 9 entries has a relative s.d. of about 1/sqrt(2 x 72) = 8 %, a ratio of
// two of them 12 %, so the bounds are 2.5 (D) and 3 (b_a) of those above the
// measured ratios.
TEST(RobustMonteCarlo, RobustStaysNearItsCleanAccuracyWhereGaussianDoesNot) {
  const int runs = Runs();
  struct Condition {
    const char* name;
    double arm, outliers;
  };
  const Condition conditions[] = {{"clean", 0.0, 0.0},
                                  {"lever arm 0.05 m", 0.05, 0.0},
                                  {"lever arm 0.10 m", 0.10, 0.0},
                                  {"lever arm 0.15 m", 0.15, 0.0},
                                  {"outliers 1 %", 0.0, 0.01},
                                  {"outliers 5 %", 0.0, 0.05},
                                  {"0.10 m and 5 %", 0.10, 0.05}};
  struct Variant {
    const char* name;
    AccGyroConfig config;
  };
  // With PEMCAL_ROBUST_MC_RUNS set (the table of docs/model.md, "Robust
  // estimation") the Gaussian variant with motion inflation is run as well.
  std::vector<Variant> variants = {{"gaussian", Gaussian()},
                                   {"student_t + motion inflation", Robust(RobustLoss::kStudentT)}};
  if (std::getenv("PEMCAL_ROBUST_MC_RUNS")) {
    variants.push_back({"gaussian + motion inflation", Robust(RobustLoss::kGaussian)});
  }
  variants.push_back({"huber + motion inflation", Robust(RobustLoss::kHuber)});
  const int nv = static_cast<int>(variants.size());
  std::vector<McResult> clean(nv);
  std::printf("%d runs per cell; RMSE of D (dimensionless) / b_a (m/s^2)\n", runs);
  std::printf("%-18s", "condition");
  for (const Variant& v : variants) std::printf(" | %-29s", v.name);
  std::printf("\n");
  for (const Condition& cond : conditions) {
    std::printf("%-18s", cond.name);
    const SimulationOptions sim = HandHeld(cond.arm, cond.outliers);
    for (int v = 0; v < nv; ++v) {
      const McResult r = MonteCarlo(sim, variants[v].config, runs);
      if (cond.arm == 0.0 && cond.outliers == 0.0) clean[v] = r;
      std::printf(" | %.5f / %.5f (%.1fx %.1fx)",
                  r.d_rmse,
                  r.b_rmse,
                  r.d_rmse / clean[v].d_rmse,
                  r.b_rmse / clean[v].b_rmse);
      const bool robust = variants[v].config.robust.loss != RobustLoss::kGaussian;
      if (robust) {
        EXPECT_LT(r.d_rmse, 2.0 * clean[v].d_rmse) << cond.name << ", " << variants[v].name;
        EXPECT_LT(r.b_rmse, 1.5 * clean[v].b_rmse) << cond.name << ", " << variants[v].name;
      }
      const bool gaussian = v == 0;
      if (gaussian && (cond.arm >= 0.1 || cond.outliers >= 0.05)) {
        EXPECT_GT(std::max(r.d_rmse / clean[v].d_rmse, r.b_rmse / clean[v].b_rmse), 2.0)
            << cond.name;
      }
    }
    std::printf("\n");
    std::fflush(stdout);
  }
}

}  // namespace
}  // namespace pemcal
