// Helpers of the model-selection Monte Carlo (model_selection_study_test.cc):
// the hand-turn protocol, one run of a configuration with the Cramer-Rao
// bounds of the chosen and of the generating model, a study over runs, and
// the checks of its counts, bands and ratios.
#ifndef PEMCAL_TESTS_MODELS_MODEL_SELECTION_STUDY_H_
#define PEMCAL_TESTS_MODELS_MODEL_SELECTION_STUDY_H_

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "apps/pemcal/commands.h"
#include "framework/statistics.h"
#include "optimizers/frozen_weights.h"
#include "optimizers/gauss_newton.h"
#include "optimizers/model_selection.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace selection_study {

using accgyro::SimulationOptions;

inline SimulationOptions HandTurns(std::uint64_t seed, double lever_arm_m) {
  std::mt19937_64 rng(seed * 7919 + 13);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  SimulationOptions o;
  o.smooth_turns = true;
  o.profile = {{3.0, -1, 0.0},
               {4.0, 0, 2 * M_PI},
               {2.0, -1, 0.0},
               {4.0, 1, 2 * M_PI},
               {2.0, -1, 0.0},
               {4.0, 2, 2 * M_PI},
               {2.0, -1, 0.0}};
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

inline std::unique_ptr<ModelConfig> Parse(const std::string& model_yaml) {
  const ConfigNode cfg = ConfigNode::LoadString("model: " + model_yaml + "\n", "study.yaml");
  const ConfigNode model = cfg.Section("model");
  model.GetString("name", "");
  auto config = Models().Create("accgyro")->ParseCalibration(model);
  cfg.Finish();
  return config;
}

struct RunResult {
  Eigen::VectorXd error;  ///< D (row-major), b_a, then r
  Eigen::VectorXd bound;  ///< variances of the same entries from the chosen model's Fisher
  Eigen::VectorXd ref;    ///< the same from the generating model's (0: not free there)
  std::vector<std::string> free;
  Eigen::Vector3d r_z = Eigen::Vector3d::Zero();  ///< (r - r_true) / se(r)
  bool r_free = false;
};

// Problems of `config` on `log` with other free blocks (plugin and config
// must outlive it).
inline SelectionProblemFactory FactoryFor(const ModelPlugin& plugin,
                                          const ModelConfig& config,
                                          std::shared_ptr<const Sequence> log) {
  return [&plugin, &config, log](const std::vector<std::string>& free,
                                 const Eigen::VectorXd* from,
                                 Eigen::VectorXd* start) {
    return plugin.CreateProblem(*plugin.WithFreeBlocks(config, free, from, start), log);
  };
}

// The selection of `config`'s plan on a log, one thread, Gauss-Newton.
inline SelectionResult Select(const ModelPlugin& plugin,
                              const ModelConfig& config,
                              const std::shared_ptr<const Sequence>& log) {
  GaussNewtonOptimizer optimizer;
  return SelectModel(plugin.Selection(config),
                     FactoryFor(plugin, config, log),
                     optimizer,
                     DerivativeMethod::kAutoDiff,
                     1,
                     nullptr,
                     nullptr);
}

// Cramer-Rao variances of D (row-major), b_a and r of the model with `free`
// blocks, from its Fisher information at the truth (0 where not free).
inline Eigen::VectorXd BoundOf(const ModelPlugin& plugin,
                               const ModelConfig& config,
                               const std::shared_ptr<const Sequence>& log,
                               const std::vector<std::string>& free,
                               const Eigen::VectorXd& truth) {
  Eigen::VectorXd start;
  const auto problem = FactoryFor(plugin, config, log)(free, &truth, &start);
  const ParameterLayout& layout = problem->layout();
  double v;
  Eigen::VectorXd g;
  Eigen::MatrixXd F;
  EXPECT_TRUE(problem->MakeObjective(DerivativeMethod::kAutoDiff)
                  ->Evaluate(layout.FreeValues(start), &v, &g, &F));
  const Eigen::MatrixXd C = F.inverse();
  Eigen::VectorXd out = Eigen::VectorXd::Zero(15);
  int j = 0;
  for (const auto& b : layout.blocks()) {
    if (!b.free) continue;
    for (int e = 0; e < b.size(); ++e) {
      if (!b.IsEntryFree(e)) continue;
      if (b.name == "accelerometer.gain_misalignment") out[e] = C(j, j);
      if (b.name == "accelerometer.bias") out[9 + e] = C(j, j);
      if (b.name == "accelerometer.lever_arm") out[12 + e] = C(j, j);
      ++j;
    }
  }
  return out;
}

// `reference`: the blocks in which the simulated truth differs from the
// nominal model (D and b_a, and r on the lever-arm logs), for a bound that
// does not depend on what the selection chose.
inline RunResult RunOne(const SimulationOptions& sim,
                        std::uint64_t seed,
                        const ModelConfig& config,
                        const std::vector<std::string>& reference = {}) {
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
  Eigen::VectorXd truth_theta =
      accgyro::PackTheta(truth.gain,
                         truth.acc_bias,
                         truth.gyro_bias,
                         Eigen::Matrix3d::Identity() * sim.acc_sigma * sim.acc_sigma,
                         Eigen::Matrix3d::Identity() * sim.gyro_sigma * sim.gyro_sigma);
  truth_theta.segment<3>(accgyro::kLeverArmOffset) = sim.lever_arm;
  bool g_free = false;
  for (const auto& b : free) g_free = g_free || b == "gyroscope.gain_misalignment";
  RunResult out;
  out.free = free;
  out.bound = BoundOf(*plugin, config, log, free, truth_theta);
  out.ref = reference.empty() ? out.bound : BoundOf(*plugin, config, log, reference, truth_theta);
  // With G free D is upper triangular (the gauge): its error is taken in
  // that gauge, against the truth moved into it.
  const Eigen::VectorXd ref = g_free ? accgyro::ToUpperTriangularGauge(truth_theta) : truth_theta;
  out.error.resize(15);
  for (int i = 0; i < 15; ++i) {
    const int offset = i < 9    ? accgyro::kGainOffset + i
                       : i < 12 ? accgyro::kAccBiasOffset + i - 9
                                : accgyro::kLeverArmOffset + i - 12;
    out.error[i] = theta[offset] - ref[offset];
  }
  out.r_free = out.bound[12] > 0.0;
  for (int e = 0; out.r_free && e < 3; ++e) {
    out.r_z[e] = out.error[12 + e] / std::sqrt(out.bound[12 + e]);
  }
  return out;
}

// Sums over the entries of D (k = 0) and of b_a (k = 1) per run: squared
// errors, the chosen model's variances and the generating model's.
struct Study {
  double rmse[2] = {0, 0}, bound[2] = {0, 0}, ref[2] = {0, 0}, r_z_rms = 0;
  int r_selected = 0, runs = 0;
  std::map<std::string, int> chosen;
  std::vector<double> e2[2], w[2];
};

inline Study RunStudy(double lever_arm_m,
                      const ModelConfig& config,
                      int runs,
                      SimulationOptions (*protocol)(std::uint64_t, double) = HandTurns) {
  Study s;
  std::vector<std::string> reference = {"accelerometer.gain_misalignment", "accelerometer.bias"};
  if (lever_arm_m > 0.0) reference.push_back("accelerometer.lever_arm");
  double e[2] = {0, 0}, b[2] = {0, 0}, z = 0;
  int n[2] = {0, 0};
  for (int m = 0; m < runs; ++m) {
    const std::uint64_t seed = 4000 + m;
    const RunResult r = RunOne(protocol(seed, lever_arm_m), seed, config, reference);
    double e2[2] = {0, 0}, w[2] = {0, 0};
    for (int i = 0; i < 12; ++i) {
      if (r.bound[i] == 0.0) continue;  // a gauge-fixed entry
      const int k = i < 9 ? 0 : 1;
      e2[k] += r.error[i] * r.error[i];
      b[k] += r.bound[i];
      w[k] += r.ref[i];
      ++n[k];
    }
    for (int k = 0; k < 2; ++k) {
      s.e2[k].push_back(e2[k]);
      s.w[k].push_back(w[k]);
      e[k] += e2[k];
      s.ref[k] += w[k];
    }
    if (r.r_free) {
      ++s.r_selected;
      z += r.r_z.squaredNorm() / 3.0;
    }
    for (const auto& c : r.free) ++s.chosen[c];
  }
  s.runs = runs;
  for (int k = 0; k < 2; ++k) {
    s.rmse[k] = std::sqrt(e[k] / n[k]);
    s.bound[k] = std::sqrt(b[k] / n[k]);
    s.ref[k] = std::sqrt(s.ref[k] / n[k]);
  }
  s.r_z_rms = s.r_selected ? std::sqrt(z / s.r_selected) : 0.0;
  return s;
}

// MSE / generating-model bound^2 of D (k = 0) or b_a (k = 1), pooled over
// runs, over `expected` (its measured value), checked against the chi-square
// band of its run count. Per run the sum of squared errors of an efficient
// estimator has mean w_m (the sum of its bound's variances) and variance at
// most 2 w_m^2 (2 w_m^2 when the entries' errors are fully correlated), so
// the pooled ratio has variance at most 2 / n_eff, n_eff = (sum w_m)^2 /
// sum w_m^2 (the runs' noise levels differ, so n_eff < runs): its spread is
// at most that of chi2_{n_eff} / n_eff, whose 0.05 % and 99.95 % quantiles
// are the band.
inline void ExpectWithinChiSquareBand(const Study& s, int k, double expected, const char* what) {
  double e = 0, w = 0, w2 = 0;
  for (int m = 0; m < s.runs; ++m) {
    e += s.e2[k][m];
    w += s.w[k][m];
    w2 += s.w[k][m] * s.w[k][m];
  }
  const int n_eff = std::max(1, static_cast<int>(w * w / w2));
  const double ratio = e / w / expected;
  const double lo = ChiSquareQuantile(0.0005, n_eff) / n_eff;
  const double hi = ChiSquareQuantile(0.9995, n_eff) / n_eff;
  std::printf("%s: MSE / bound^2 %.3f = %.3f x expected, band [%.3f, %.3f] (n_eff %d)\n",
              what,
              e / w,
              ratio,
              lo,
              hi,
              n_eff);
  EXPECT_GT(ratio, lo) << what;
  EXPECT_LT(ratio, hi) << what;
}

// The ratio of two studies' RMSE of D (k = 0) or b_a (k = 1) on the same logs
// and its jackknife standard error over the runs (the two share each log, so
// their errors are correlated and the ratio varies less than either RMSE).
inline std::pair<double, double> RmseRatio(const Study& a, const Study& b, int k) {
  const auto ratio = [&](int skip) {
    double ea = 0, eb = 0;
    for (int m = 0; m < a.runs; ++m) {
      if (m == skip) continue;
      ea += a.e2[k][m];
      eb += b.e2[k][m];
    }
    return std::sqrt(ea / eb);
  };
  double mean = 0, var = 0;
  std::vector<double> loo;
  for (int m = 0; m < a.runs; ++m) loo.push_back(ratio(m));
  for (double v : loo) mean += v / a.runs;
  for (double v : loo) var += (v - mean) * (v - mean);
  return {ratio(-1), std::sqrt(var * (a.runs - 1) / a.runs)};
}

// Exactly `expected` runs chose each candidate block (absent: none).
inline void ExpectChosen(const Study& s,
                         const std::map<std::string, int>& expected,
                         const char* what) {
  for (const std::string& block : accgyro::DefaultSelectionCandidates()) {
    const auto it = s.chosen.find(block);
    const auto want = expected.find(block);
    EXPECT_EQ(it == s.chosen.end() ? 0 : it->second, want == expected.end() ? 0 : want->second)
        << what << ": " << block;
  }
}

inline void Print(const char* name, const Study& s) {
  std::printf(
      "%-28s RMSE D %.5f (bound %.5f, %.2fx; generating model's %.2fx)  b_a %.5f m/s^2 "
      "(bound %.5f, %.2fx; %.2fx)",
      name,
      s.rmse[0],
      s.bound[0],
      s.rmse[0] / s.bound[0],
      s.rmse[0] / s.ref[0],
      s.rmse[1],
      s.bound[1],
      s.rmse[1] / s.bound[1],
      s.rmse[1] / s.ref[1]);
  if (s.r_selected) std::printf("  r free in %d runs, RMS z %.2f", s.r_selected, s.r_z_rms);
  std::printf("\n   chosen:");
  for (const auto& [b, n] : s.chosen) std::printf(" %s %d/%d;", b.c_str(), n, s.runs);
  std::printf("\n");
}

}  // namespace selection_study
}  // namespace pemcal

#endif  // PEMCAL_TESTS_MODELS_MODEL_SELECTION_STUDY_H_
