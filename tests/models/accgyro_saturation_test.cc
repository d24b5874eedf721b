// Clipped sensors (framework/saturation.h) in the accgyro model: fast hand
// turns whose rate exceeds the gyroscope's range (500 deg/s), and an
// accelerometer whose range their centripetal acceleration exceeds.
//
// The mirror of each test is the same fit with detection off
// (saturation.min_run: 0), where the clipped samples are taken at face value.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "apps/pemcal/commands.h"
#include "framework/model_fit.h"
#include "models/accgyro/accgyro_model.h"
#include "optimizers/gauss_newton.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

using accgyro::SimulationOptions;

const std::vector<std::string> kTrueModel = {"accelerometer.gain_misalignment",
                                             "accelerometer.bias",
                                             "gyroscope.bias",
                                             "gyroscope.gain_misalignment",
                                             "accelerometer.lever_arm"};
constexpr double kGyroRange = 8.73;  // rad/s: +-500 deg/s

// The hand-held protocol of tests/test_utils (13 turns of 90 deg putting
// gravity along +-x, +-y, +-z) with the turns done in 0.22-0.30 s (peaks
// 10.5-14.3 rad/s: a hand does not repeat one speed, and with one speed a
// gyroscope gain would absorb the clips), at 102.4 Hz, the accelerometer
// 6 cm from the centre of the turns and a gyroscope gain off by 1-1.5 %
// (as LeverArm.FastHandTurnsFitToTheNoise).
SimulationOptions FastTurns() {
  SimulationOptions sim = testing::HandHeldSimulation(0.06, 0.0);
  int turn = 0;
  for (accgyro::ProfileSegment& s : sim.profile) {
    if (s.axis >= 0) s.duration_s = 0.22 + 0.02 * (turn++ % 5);
  }
  sim.sample_rate_hz = 102.4;
  sim.acc_sigma = 0.03;
  sim.gyro_sigma = 0.005;
  sim.gyro_gain << 1.01, 0.004, -0.003, -0.002, 0.99, 0.005, 0.003, -0.004, 1.015;
  return sim;
}

struct ClippedLog {
  std::shared_ptr<const Sequence> log;
  accgyro::SimulatedTruth truth;
};

ClippedLog Clipped(const SimulationOptions& sim, int seed, double acc_range, double gyro_range) {
  ClippedLog out;
  Sequence seq = accgyro::Simulate(sim, seed, &out.truth);
  for (auto& a : seq.acc) a = a.cwiseMax(-acc_range).cwiseMin(acc_range);
  for (auto& g : seq.gyro) g = g.cwiseMax(-gyro_range).cwiseMin(gyro_range);
  out.log = std::make_shared<const Sequence>(std::move(seq));
  return out;
}

SaturationOptions Off() {
  SaturationOptions o;
  o.min_run = 0;
  return o;
}

struct Fit {
  double mean_nis = 0.0;
  double largest_z_acc = 0.0;  ///< largest |estimate - truth| / s.e. over D and b_a
  double largest_z = 0.0;      ///< over every free entry
  int acc_clipped = 0, gyro_clipped = 0;
};

// The true model fitted to the log with `saturation`, against the truth
// (whose D is upper triangular, the frame gauge with G free).
Fit FitTrueModel(const ClippedLog& c,
                 const SimulationOptions& sim,
                 const SaturationOptions& saturation) {
  accgyro::AccGyroConfig config;
  config.free = kTrueModel;
  config.saturation = saturation;
  const accgyro::AccGyroSetup setup = accgyro::SetUpAccGyro(config, c.log);
  Fit fit;
  fit.acc_clipped = setup.acc_saturation.count();
  fit.gyro_clipped = setup.gyro_saturation.count();
  const auto problem = Models().Create("accgyro")->CreateProblem(config, c.log);
  const auto objective = problem->MakeObjective(DerivativeMethod::kAutoDiff);
  Eigen::VectorXd x = problem->layout().FreeValues();
  const Summary s = GaussNewtonOptimizer().Minimize(*objective, &x);
  EXPECT_TRUE(s.IsConverged()) << s.BriefReport();
  const Eigen::VectorXd theta = problem->layout().Expand(x);
  fit.mean_nis = problem->Diagnose(theta).mean_nis;
  double cost;
  Eigen::VectorXd g;
  Eigen::MatrixXd fisher;
  EXPECT_TRUE(objective->Evaluate(x, &cost, &g, &fisher));
  const Eigen::VectorXd se = fisher.inverse().diagonal().cwiseSqrt();
  Eigen::VectorXd truth = theta;
  for (int i = 0; i < 9; ++i) {
    truth[accgyro::kGainOffset + i] = c.truth.gain(i / 3, i % 3);
    truth[accgyro::kGyroGainOffset + i] = c.truth.gyro_gain(i / 3, i % 3);
  }
  truth.segment<3>(accgyro::kAccBiasOffset) = c.truth.acc_bias;
  truth.segment<3>(accgyro::kGyroBiasOffset) = c.truth.gyro_bias;
  truth.segment<3>(accgyro::kLeverArmOffset) = sim.lever_arm;
  const Eigen::VectorXd z = (x - problem->layout().FreeValues(truth)).cwiseQuotient(se);
  const std::vector<std::string> names = problem->layout().FreeEntryNames();
  for (int i = 0; i < z.size(); ++i) {
    fit.largest_z = std::max(fit.largest_z, std::abs(z[i]));
    if (names[i].rfind("accelerometer.gain", 0) == 0 ||
        names[i].rfind("accelerometer.bias", 0) == 0) {
      fit.largest_z_acc = std::max(fit.largest_z_acc, std::abs(z[i]));
    }
  }
  return fit;
}

// 126 of the 3317 samples read +-8.73 rad/s. Repaired, with the repair's
// uncertainty about the clipped axis and the accelerometer left out to the
// next rest, the true model fits to the noise: mean NIS 2.77 (below 3: the
// left-out samples' NIS is about 0), D and b_a within 1.9 standard errors,
// every entry within 2.2 (24 entries). Taken at face value the clips leave
// a mean NIS of 517, D and b_a 245 standard errors off and G 1740. Bounds:
// the mean NIS within 4 sampling s.d. of the measured 2.77 (NIS of dimension
// 3 has variance 6: s.d. sqrt(6 / 3317) = 0.043 for the mean), the largest
// |z| at 1.35x and 1.37x the measured ones, the mirror's at 1/1.5 of its
// measured values.
TEST(Saturation, GyroscopeClipsOnFastTurns) {
  const SimulationOptions sim = FastTurns();
  const ClippedLog c = Clipped(sim, 7, 1e9, kGyroRange);
  const Fit on = FitTrueModel(c, sim, SaturationOptions());
  EXPECT_EQ(on.gyro_clipped, 126);
  EXPECT_EQ(on.acc_clipped, 0);
  EXPECT_NEAR(on.mean_nis, 2.77, 4.0 * std::sqrt(6.0 / 3317));
  EXPECT_LT(on.largest_z_acc, 2.5);
  EXPECT_LT(on.largest_z, 3.0);
  const Fit off = FitTrueModel(c, sim, Off());
  EXPECT_GT(off.mean_nis, 517.0 / 1.5);
  EXPECT_GT(off.largest_z_acc, 245.0 / 1.5);
  std::printf(
      "gyroscope clipped at %.2f rad/s (%d samples): mean NIS %.2f, largest |z| of D, b_a "
      "%.2f, of every entry %.2f; taken at face value %.2f, %.2f, %.2f\n",
      kGyroRange,
      on.gyro_clipped,
      on.mean_nis,
      on.largest_z_acc,
      on.largest_z,
      off.mean_nis,
      off.largest_z_acc,
      off.largest_z);
}

// The accelerometer clipped at 15 m/s^2 (38 samples at the turns' peaks):
// left out, the fit is as good as on the unclipped log (mean NIS 3.14, D and
// b_a within 2.2 s.e.); taken at face value, NIS 27.7 and 23 s.e. Bounds:
// the mean NIS within 4 sampling s.d. of 3 (sqrt(6 / 3317) = 0.043 each),
// the largest |z| at 1.38x the measured one, the mirror's at 1/1.5 of its
// measured values.
TEST(Saturation, AccelerometerClipsAreLeftOut) {
  const SimulationOptions sim = FastTurns();
  const ClippedLog c = Clipped(sim, 7, 15.0, 1e9);
  const Fit on = FitTrueModel(c, sim, SaturationOptions());
  EXPECT_EQ(on.acc_clipped, 38);
  EXPECT_EQ(on.gyro_clipped, 0);
  EXPECT_NEAR(on.mean_nis, 3.0, 4.0 * std::sqrt(6.0 / 3317));
  EXPECT_LT(on.largest_z_acc, 3.0);
  const Fit off = FitTrueModel(c, sim, Off());
  EXPECT_GT(off.mean_nis, 27.7 / 1.5);
  EXPECT_GT(off.largest_z_acc, 23.4 / 1.5);
  std::printf(
      "accelerometer clipped at 15 m/s^2 (%d samples): mean NIS %.2f, largest |z| of D, "
      "b_a %.2f; taken at face value %.2f, %.2f\n",
      on.acc_clipped,
      on.mean_nis,
      on.largest_z_acc,
      off.mean_nis,
      off.largest_z_acc);
}

// The clip noise depends on the attitude, and so on every parameter: its
// gradient against central differences, away from the truth.
TEST(Saturation, GradientMatchesCentralDifferences) {
  SimulationOptions sim = FastTurns();
  sim.profile.resize(8);  // the first rest and 4 turns
  const ClippedLog c = Clipped(sim, 7, 1e9, kGyroRange);
  accgyro::AccGyroConfig config;
  config.free = kTrueModel;
  const auto problem = Models().Create("accgyro")->CreateProblem(config, c.log);
  // Near the truth (D upper triangular: the frame gauge), where the cost is
  // smooth enough for the differences' step.
  Eigen::VectorXd theta = problem->layout().values();
  for (int i = 0; i < 9; ++i) {
    theta[accgyro::kGainOffset + i] = i / 3 > i % 3 ? 0.0 : c.truth.gain(i / 3, i % 3) + 0.002;
    theta[accgyro::kGyroGainOffset + i] = c.truth.gyro_gain(i / 3, i % 3) - 0.002;
  }
  theta.segment<3>(accgyro::kAccBiasOffset) = c.truth.acc_bias + Eigen::Vector3d(0.01, -0.01, 0.02);
  theta.segment<3>(accgyro::kLeverArmOffset) = sim.lever_arm + Eigen::Vector3d(0.01, -0.01, 0.005);
  accgyro::AccGyroConfig check = config;
  ASSERT_GT(accgyro::SetUpAccGyro(check, c.log).gyro_saturation.count(), 0);
  const auto objective = problem->MakeObjective(DerivativeMethod::kAutoDiff);
  // Richardson's extrapolation of two central differences (error O(h^4)):
  // the gain entries' gradients reach 1e5 on these fast turns, where one
  // central difference at h = 1e-5 is off by 1e-6 relative on its own.
  const Eigen::VectorXd x = problem->layout().FreeValues(theta);
  double v;
  Eigen::VectorXd g;
  ASSERT_TRUE(objective->Evaluate(x, &v, &g, nullptr));
  auto cost = [&](const Eigen::VectorXd& xi) {
    double c = 0.0;
    EXPECT_TRUE(objective->Evaluate(xi, &c, nullptr, nullptr));
    return c;
  };
  const Eigen::VectorXd coarse = testing::CentralGradient(cost, x, 2e-5);
  const Eigen::VectorXd fine = testing::CentralGradient(cost, x, 1e-5);
  const Eigen::VectorXd fd = (4.0 * fine - coarse) / 3.0;
  const std::vector<std::string> names = problem->layout().FreeEntryNames();
  for (int i = 0; i < x.size(); ++i) {
    EXPECT_LE(std::abs(g[i] - fd[i]), 1e-6 * std::max(1.0, std::abs(g[i])))
        << names[i] << ": autodiff " << g[i] << " vs differences " << fd[i];
  }
}

// configs/accgyro.yaml (model.free: auto) on the clipped log, as a user
// runs it: converged, D D^T within 0.002 and b_a within 0.0011 m/s^2 of the
// truth; the result says how many samples were clipped. With detection off
// it converges too, but G absorbs the clips (15 % off) and D D^T is 0.055
// off, b_a 0.146 m/s^2. Bounds: 1.5x the measured 0.00194 and 0.0011, and
// the mirror's 1/1.5 of its measured 0.055 and 0.152.
TEST(Saturation, DefaultConfigOnClippedTurns) {
  const SimulationOptions sim = FastTurns();
  const ClippedLog c = Clipped(sim, 7, 1e9, kGyroRange);
  const std::string dir = testing::MakeTempDir("saturation");
  SaveSequence(*c.log, dir + "/log.csv");
  auto run = [&](bool detect, double* dd_error, double* bias_error, double* gyro_gain_error) {
    YAML::Node cfg = YAML::LoadFile("configs/accgyro.yaml");
    cfg["data"]["path"] = dir + "/log.csv";
    if (!detect) cfg["model"]["saturation"]["min_run"] = 0;
    cfg["output"] = YAML::Node(YAML::NodeType::Map);
    cfg["output"]["path"] = dir + "/result.yaml";
    std::ofstream(dir + "/config.yaml") << cfg;
    CalibrateRequest request;
    request.config_path = dir + "/config.yaml";
    const CalibrationOutcome out = Calibrate(request, nullptr);
    const Eigen::Matrix3d D = accgyro::GainOf(out.theta);
    *dd_error = (D * D.transpose() - c.truth.gain * c.truth.gain.transpose()).cwiseAbs().maxCoeff();
    *bias_error =
        (out.theta.segment<3>(accgyro::kAccBiasOffset) - c.truth.acc_bias).cwiseAbs().maxCoeff();
    const Eigen::Matrix3d G = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(
        out.theta.data() + accgyro::kGyroGainOffset);
    *gyro_gain_error = (G - c.truth.gyro_gain).cwiseAbs().maxCoeff();
    return out.summary.termination;
  };
  double dd, b, gg, dd_off, b_off, gg_off;
  EXPECT_EQ(run(true, &dd, &b, &gg), TerminationType::kConverged);
  const std::string result = testing::ReadFile(dir + "/result.yaml");
  EXPECT_NE(result.find("gyroscope_samples: 126"), std::string::npos) << result;
  const TerminationType off = run(false, &dd_off, &b_off, &gg_off);
  std::filesystem::remove_all(dir);
  EXPECT_LT(dd, 1.5 * 0.00194);
  EXPECT_LT(b, 1.5 * 0.0011);
  EXPECT_TRUE(off != TerminationType::kConverged || dd_off > 0.055 / 1.5);
  EXPECT_TRUE(off != TerminationType::kConverged || gg_off > 0.152 / 1.5);
  std::printf(
      "default config: D D^T error %.5f, b_a error %.4f m/s^2, G error %.4f; detection "
      "off: %s, %.5f, %.4f, %.4f\n",
      dd,
      b,
      gg,
      ToString(off).c_str(),
      dd_off,
      b_off,
      gg_off);
}

}  // namespace
}  // namespace pemcal
