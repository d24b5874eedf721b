// The default configuration (configs/accgyro.yaml, model.free: auto) on
// every bundled real log, with only the data path, the units and gravity
// taken from the log's own config in configs/real/: the spread of the
// calibrated norm at rest against a static fit to the same rests, the model
// chosen and the misfit gate. Prints the table of docs/results.md, "The
// default config on the bundled real logs".
//
// The static fit is the multi-position calibration: D upper triangular and
// b_a minimising the RMS over the rests of |D^-1 (rest mean - b_a)| - g, the
// very figure compared; no calibration from the same rests does better by
// it, and with 9 parameters on 15-40 rests it also fits part of the rests'
// own noise.
//
// Asserted per log, from the values measured on this release (the table at
// the end):
// the ratio to the static fit below 1.1 times the measured one (MPU-9150 #2
// 1.46x on 24 rests, Xsens 1.08x on 40, imucal 1.06x on 15); the mean NIS
// within a factor 1.1 of the measured one (3.04, 3.05, 3.00); the blocks
// chosen, exactly; and the misfit gate's verdict, good on all three. The
// calibration and the static fit are deterministic, so the factor 1.1 is room
// for a change of the model that moves these figures by a few per cent, not
// for noise. What it catches: with the knock detector off
// (framework/stationary.cc, RemoveKnocks) imucal's session keeps 12 rests,
// its mean NIS is 7.09 (above 3.00 x 1.1), its ratio 1.26x (above 1.06 x 1.1;
// the former bound of 1.4 let it pass) and the selection leaves b_g out.
// (The target of 1.05x is not reached on the MPU-9150 and imucal logs; their
// published or peer calibrations are 1.3-1.4x the static fit as well, see
// the "Real recordings" table of docs/results.md. Where rest means scatter by noise
// alone, even the truth is expected at sqrt(n / (n - 9)) times the static
// fit: 1.26x, 1.14x and 1.58x for these 24, 40 and 15 rests. Printed too:
// the noise of each rest mean's calibrated norm, from its own samples; on
// MPU-9150 #2 it is 0.0041 m/s^2, above the default config's 0.0034.)
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <ostream>
#include <string>

#include "apps/pemcal/commands.h"
#include "framework/model_fit.h"
#include "framework/stationary.h"
#include "models/accgyro/accgyro_filter.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

std::vector<SampleRange> Rests(const Sequence& log) {
  std::vector<SampleRange> out;
  for (const SampleRange& part : log.parts) {
    for (const SampleRange& r : DetectStationary(log, part, StationaryOptions()).segments) {
      out.push_back(r);
    }
  }
  return out;
}

std::vector<Eigen::Vector3d> RestMeans(const Sequence& log, const std::vector<SampleRange>& rests) {
  std::vector<Eigen::Vector3d> out;
  for (const SampleRange& r : rests) {
    Eigen::Vector3d m = Eigen::Vector3d::Zero();
    for (int k = r.begin; k < r.end; ++k) m += log.acc[k];
    out.push_back(m / r.size());
  }
  return out;
}

// The RMS noise of the calibrated norm of a rest mean: per rest, the variance of the mean of
// u^T T y (u the calibrated gravity direction) from the means of blocks of `block` samples
// (batch means: robust to correlated noise), averaged over the rests.
double RestMeanNoise(const Sequence& log,
                     const std::vector<SampleRange>& rests,
                     const Eigen::Matrix3d& T,
                     const Eigen::Vector3d& b,
                     int block) {
  double sum = 0.0;
  int n = 0;
  for (const SampleRange& r : rests) {
    Eigen::Vector3d m = Eigen::Vector3d::Zero();
    for (int k = r.begin; k < r.end; ++k) m += log.acc[k];
    m /= r.size();
    const Eigen::Vector3d u = (T * (m - b)).normalized();
    const int blocks = r.size() / block;
    if (blocks < 2) continue;
    std::vector<double> bm(blocks, 0.0);
    for (int j = 0; j < blocks; ++j) {
      for (int k = 0; k < block; ++k) bm[j] += u.dot(T * log.acc[r.begin + j * block + k]);
      bm[j] /= block;
    }
    double mean = 0.0, var = 0.0;
    for (double v : bm) mean += v / blocks;
    for (double v : bm) var += (v - mean) * (v - mean) / (blocks - 1);
    sum += var / blocks;
    ++n;
  }
  return std::sqrt(sum / n);
}

double NormSpread(const std::vector<Eigen::Vector3d>& means,
                  const Eigen::Matrix3d& T,
                  const Eigen::Vector3d& b,
                  double g,
                  Eigen::VectorXd* residuals = nullptr) {
  double sum = 0.0;
  if (residuals) residuals->resize(means.size());
  for (std::size_t i = 0; i < means.size(); ++i) {
    const double e = (T * (means[i] - b)).norm() - g;
    if (residuals) (*residuals)[i] = e;
    sum += e * e;
  }
  return std::sqrt(sum / means.size());
}

// T = D^-1 upper triangular (6) and b (3) by Gauss-Newton with a
// central-difference Jacobian, from T = I, b = 0.
double StaticFitSpread(const std::vector<Eigen::Vector3d>& means, double g) {
  Eigen::VectorXd p = Eigen::VectorXd::Zero(9);
  p[0] = p[3] = p[5] = 1.0;
  auto unpack = [](const Eigen::VectorXd& q, Eigen::Matrix3d* T, Eigen::Vector3d* b) {
    *T << q[0], q[1], q[2], 0, q[3], q[4], 0, 0, q[5];
    *b = q.tail<3>();
  };
  Eigen::Matrix3d T;
  Eigen::Vector3d b;
  for (int it = 0; it < 50; ++it) {
    Eigen::VectorXd r;
    unpack(p, &T, &b);
    NormSpread(means, T, b, g, &r);
    Eigen::MatrixXd J(r.size(), 9);
    for (int j = 0; j < 9; ++j) {
      Eigen::VectorXd qp = p, qm = p, rp, rm;
      qp[j] += 1e-7;
      qm[j] -= 1e-7;
      unpack(qp, &T, &b);
      NormSpread(means, T, b, g, &rp);
      unpack(qm, &T, &b);
      NormSpread(means, T, b, g, &rm);
      J.col(j) = (rp - rm) / 2e-7;
    }
    const Eigen::VectorXd step = J.colPivHouseholderQr().solve(-r);
    p += step;
    if (step.norm() < 1e-12) break;
  }
  unpack(p, &T, &b);
  return NormSpread(means, T, b, g);
}

struct Case {
  const char* name;
  const char* real_config;  ///< where the data path, units and gravity come from
  double ratio;             ///< measured: spread / static spread
  double mean_nis;          ///< measured
  const char* chosen;       ///< the blocks the selection frees, in its order
};

std::ostream& operator<<(std::ostream& out, const Case& c) { return out << c.name; }

class DefaultConfigOnRealLogs : public ::testing::TestWithParam<Case> {};

TEST_P(DefaultConfigOnRealLogs, RestNormsNearTheStaticFit) {
  const Case c = GetParam();
  const std::string dir = testing::MakeTempDir("default_config");
  YAML::Node cfg = YAML::LoadFile("configs/accgyro.yaml");
  const YAML::Node real = YAML::LoadFile(c.real_config);
  const std::filesystem::path real_dir = std::filesystem::absolute(c.real_config).parent_path();
  cfg["data"]["path"] = (real_dir / real["data"]["path"].as<std::string>()).string();
  cfg["data"]["units"] = real["data"]["units"];
  cfg["model"]["gravity"] = real["model"]["gravity"];
  cfg["output"] = YAML::Node(YAML::NodeType::Map);
  cfg["output"]["path"] = dir + "/result.yaml";
  const std::string path = dir + "/config.yaml";
  std::ofstream(path) << cfg;
  CalibrateRequest request;
  request.config_path = path;
  const CalibrationOutcome out = Calibrate(request, nullptr);
  std::filesystem::remove_all(dir);
  ASSERT_EQ(out.summary.termination, TerminationType::kConverged) << out.summary.message;

  const double g = real["model"]["gravity"].as<double>();
  const std::vector<SampleRange> rests = Rests(*out.log);
  const std::vector<Eigen::Vector3d> means = RestMeans(*out.log, rests);
  const Eigen::Matrix3d D = accgyro::GainOf(out.theta);
  const double ours =
      NormSpread(means, D.inverse(), out.theta.segment<3>(accgyro::kAccBiasOffset), g);
  const double fit = StaticFitSpread(means, g);
  std::string chosen;
  for (const auto& b : out.selection.free) chosen += (chosen.empty() ? "" : ", ") + b;
  std::printf(
      "%s: %zu rests; norm spread %.4f m/s^2, static fit %.4f (%.2fx); mean NIS %.2f, "
      "max autocorrelation %.2f (%s); model: %s\n",
      c.name,
      means.size(),
      ours,
      fit,
      ours / fit,
      out.diagnostics.front().mean_nis,
      out.diagnostics.front().max_autocorrelation,
      AssessModelFit(out.diagnostics.front()).poor ? "poor fit" : "good fit",
      chosen.c_str());
  // The rest means' own noise along gravity (batch means of 0.1 s): what
  // the true calibration itself scores on this figure, on average.
  const int block = std::max(1, static_cast<int>(std::lround(0.1 / out.log->MedianPeriod())));
  std::printf(
      "  noise of the rest means' calibrated norm (batch means of %d samples): %.4f m/s^2\n",
      block,
      RestMeanNoise(
          *out.log, rests, D.inverse(), out.theta.segment<3>(accgyro::kAccBiasOffset), block));
  EXPECT_LT(ours, 1.1 * c.ratio * fit);
  const double nis = out.diagnostics.front().mean_nis;
  EXPECT_GT(nis, c.mean_nis / 1.1);
  EXPECT_LT(nis, c.mean_nis * 1.1);
  EXPECT_EQ(chosen, c.chosen);
  EXPECT_FALSE(AssessModelFit(out.diagnostics.front()).poor);
}

constexpr const char* kAllButTilt =
    "accelerometer.gain_misalignment, accelerometer.bias, gyroscope.bias, "
    "accelerometer.lever_arm, gyroscope.gain_misalignment, accelerometer.motion_noise_log_sd";

INSTANTIATE_TEST_SUITE_P(
    EveryLog,
    DefaultConfigOnRealLogs,
    ::testing::Values(
        Case{"mpu9150_1",
             "configs/real/mpu9150_imu1.yaml",
             1.46,
             3.04,
             "accelerometer.gain_misalignment, accelerometer.bias, gyroscope.bias, initial_tilt, "
             "accelerometer.lever_arm, gyroscope.gain_misalignment, "
             "accelerometer.motion_noise_log_sd"},
        Case{"xsens", "configs/real/xsens.yaml", 1.08, 3.05, kAllButTilt},
        Case{"imucal",
             "configs/real/imucal_ferraris.yaml",
             1.06,
             3.00,
             "accelerometer.gain_misalignment, accelerometer.bias, gyroscope.bias, "
             "accelerometer.lever_arm, accelerometer.motion_noise_log_sd"}),
    [](const ::testing::TestParamInfo<Case>& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace pemcal
