// Held runs (framework/held_runs.h, docs/theory.md section 2) on whole
// calibrations of the accgyro model: the same log calibrated with its rests
// entered through their mean and scatter after a prefix of samples (the
// default) and with one update per sample (model.ekf.rest_batching: false).
// The difference of the two estimates, entry by entry in standard errors of
// the per-sample fit, is what held runs cost in accuracy.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>

#include "apps/pemcal/commands.h"
#include "models/accgyro/accgyro_simulator.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

// `config` with its model section given `ekf` options and its optimizer a
// convergence tolerance of 1e-8 standard errors (the default 1e-3 is larger
// than the differences measured here).
std::string WithEkf(std::string config, const std::string& ekf) {
  const std::string model = "model:\n  name: accgyro\n";
  const auto at = config.find(model);
  EXPECT_NE(at, std::string::npos);
  config.insert(at + model.size(), "  ekf: " + ekf + "\n");
  const std::string optimizer = "optimizer:\n";
  const auto o = config.find(optimizer);
  EXPECT_NE(o, std::string::npos);
  config.insert(o + optimizer.size(), "  scaled_gradient_tolerance: 1e-8\n");
  return config;
}

CalibrationOutcome CalibrateText(const std::string& text,
                                 std::shared_ptr<const Sequence> log,
                                 const std::string& data_path) {
  CalibrateRequest request;
  request.config_path = "held_runs.yaml";
  request.config_text = text;
  request.log = std::move(log);
  if (!data_path.empty()) request.data_path = data_path;
  request.require_output_path = false;
  request.write_files = false;
  CalibrationOutcome out = Calibrate(request, nullptr);
  EXPECT_EQ(out.summary.termination, TerminationType::kConverged) << out.summary.BriefReport();
  return out;
}

// The largest |theta_batched - theta_sequential| / se over the free entries,
// se from the sequential fit's covariance.
double ShiftInStandardErrors(const CalibrationOutcome& batched, const CalibrationOutcome& seq) {
  const ParameterLayout& layout = seq.problem->layout();
  const Eigen::VectorXd a = layout.FreeValues(batched.theta), b = layout.FreeValues(seq.theta);
  EXPECT_TRUE(seq.fisher_invertible);
  double worst = 0.0;
  for (int i = 0; i < a.size(); ++i) {
    worst = std::max(worst, std::abs(a[i] - b[i]) / std::sqrt(seq.covariance(i, i)));
  }
  return worst;
}

// The simulated hand-held log of the robust Monte Carlo (13 smooth 90 deg
// turns with 2 s rests, sigma_a = 0.02 m/s^2), D, b_a, b_g and G free.
// Measured: the estimate moves by 4.0e-5 standard errors (the default
// prefix of 64). Bound 2e-4, 5x that, and far above the optimizer's own
// scatter at this tolerance; a mean update with R instead of R / n (each rest
// giving n times too little information) moves it by 0.76 standard errors.
TEST(AccGyroHeldRuns, SimulatedHandHeldLogMovesTheEstimateByFarLessThanItsStandardError) {
  accgyro::SimulatedTruth truth;
  auto log = std::make_shared<const Sequence>(
      accgyro::Simulate(testing::HandHeldSimulation(0.0, 0.0), 3, &truth));
  const std::string config =
      "model:\n  name: accgyro\n  gravity: 9.81\n  free: [accelerometer.gain_misalignment, "
      "accelerometer.bias, gyroscope.bias, gyroscope.gain_misalignment]\n"
      "optimizer:\n  name: gauss_newton\n  derivatives: autodiff\n  max_iterations: 50\n";
  const CalibrationOutcome batched =
      CalibrateText(WithEkf(config, "{rest_batching: true}"), log, "");
  const CalibrationOutcome seq = CalibrateText(WithEkf(config, "{rest_batching: false}"), log, "");
  const double shift = ShiftInStandardErrors(batched, seq);
  std::printf("simulated hand-held log: held runs move the estimate by %.2e s.e.\n", shift);
  EXPECT_LT(shift, 2e-4);
}

// The bundled Xsens log (configs/real/xsens.yaml: D, b_a, b_g, G free,
// motion inflation), 70 % rest. Its rests are hand-held, so the attitude
// drifts a little within each and the held-attitude model is itself an
// approximation there: measured, the estimate moves by 0.041 standard
// errors with the default prefix of 64 samples, 0.110 with 16 and 0.0033
// with 256. Bounds 1.5x those (0.06, 0.165, 0.005), so the prefix's effect (a
// factor 3 and 12 between these) is checked too; the optimizer's own scatter
// at this tolerance is far below 1e-4.
TEST(AccGyroRealData, XsensHeldRunsMoveTheEstimateByLittleAndLessWithALongerPrefix) {
  std::ifstream in("configs/real/xsens.yaml");
  ASSERT_TRUE(in.good());
  std::stringstream text;
  text << in.rdbuf();
  const std::string data = "data/imu_tk_xsens/xsens.csv";
  const CalibrationOutcome seq =
      CalibrateText(WithEkf(text.str(), "{rest_batching: false}"), nullptr, data);
  const struct {
    int prefix;
    double bound;
  } cases[] = {{64, 0.06}, {16, 0.165}, {256, 0.005}};
  for (const auto& c : cases) {
    const CalibrationOutcome batched = CalibrateText(
        WithEkf(text.str(),
                "{rest_batching: true, rest_batching_prefix: " + std::to_string(c.prefix) + "}"),
        nullptr,
        data);
    const double shift = ShiftInStandardErrors(batched, seq);
    std::printf(
        "Xsens log, prefix %d: held runs move the estimate by %.4f s.e.\n", c.prefix, shift);
    EXPECT_LT(shift, c.bound) << "prefix " << c.prefix;
  }
}

}  // namespace
}  // namespace pemcal
