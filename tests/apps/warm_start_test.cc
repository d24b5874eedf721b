// The warm start of long logs (optimizer.warm_start_samples) changes where
// the fit of the whole log starts, not where it ends: the estimate, cost and
// Fisher information equal those of a cold start.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "apps/pemcal/commands.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

std::string Config(int warm_start_samples) {
  return "data: {path: sim.csv}\n"
         "model:\n"
         "  name: accgyro\n"
         "  free: [accelerometer.gain_misalignment, accelerometer.bias]\n"
         "simulation:\n"
         "  sample_rate_hz: 100\n"
         "  repeat: 6\n"
         "  initial_orientation_deg: [20, -30, 0]\n"
         "  noise: {accelerometer_sigma: 0.3, gyroscope_sigma: 0.1}\n"
         "  truth: {accelerometer: {gain_misalignment: [[1.05, 0.02, -0.03], [0.01, 0.96, 0.04],"
         " [-0.02, 0.03, 1.02]], bias: [0.1, -0.2, 0.15]}}\n"
         "optimizer: {name: gauss_newton, warm_start_samples: " +
         std::to_string(warm_start_samples) +
         "}\n"
         "output: {path: result_" +
         std::to_string(warm_start_samples) + ".yaml}\n";
}

TEST(WarmStart, SameEstimateAsAColdStartInFewerWholeLogPasses) {
  const std::string dir = testing::MakeTempDir("warm_start");
  ASSERT_FALSE(dir.empty());
  CalibrationOutcome out[2];
  std::string log_text[2];
  const int samples[2] = {0, 1000};  // the log has 6 x 1600 = 9600 > 4 x 1000 samples
  for (int i = 0; i < 2; ++i) {
    const std::string config = dir + "/c" + std::to_string(i) + ".yaml";
    std::ofstream(config) << Config(samples[i]);
    if (i == 0) {
      SimulateRequest sim;
      sim.config_path = config;
      sim.output_path = dir + "/sim.csv";
      SimulateCommand(sim, nullptr);
    }
    CalibrateRequest request;
    request.config_path = config;
    std::ostringstream log;
    out[i] = Calibrate(request, &log);
    log_text[i] = log.str();
  }
  EXPECT_EQ(log_text[0].find("warm start"), std::string::npos);
  EXPECT_NE(log_text[1].find("warm start: the first 1000 samples"), std::string::npos)
      << log_text[1];
  // Parity as between backends: cost to 1e-8 relative, parameters within
  // 1e-3 of their standard errors.
  const double c0 = out[0].summary.final_cost, c1 = out[1].summary.final_cost;
  EXPECT_NEAR(c1, c0, 1e-8 * std::abs(c0));
  const Eigen::VectorXd x0 = out[0].problem->layout().FreeValues(out[0].theta);
  const Eigen::VectorXd x1 = out[1].problem->layout().FreeValues(out[1].theta);
  for (int j = 0; j < x0.size(); ++j) {
    EXPECT_NEAR(x1[j], x0[j], 1e-3 * std::sqrt(out[0].covariance(j, j))) << "entry " << j;
  }
  EXPECT_LT((out[1].fisher - out[0].fisher).norm(), 1e-6 * out[0].fisher.norm());
  // The point of it: fewer passes with derivatives over the whole log.
  EXPECT_LT(out[1].summary.evaluations.curvature, out[0].summary.evaluations.curvature);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace pemcal
