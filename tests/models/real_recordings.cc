// The helpers of the real-recording tests (see real_recordings.h).
#include "tests/models/real_recordings.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "framework/rotation.h"
#include "framework/stationary.h"
#include "models/accgyro/accgyro_filter.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace real_recordings {

using accgyro::kAccBiasOffset;
using accgyro::kGainOffset;
using accgyro::kGyroBiasOffset;
using accgyro::kGyroGainOffset;

CalibrationOutcome CalibrateConfig(const std::string& config) {
  const std::string dir = testing::MakeTempDir("real_recordings");
  CalibrateRequest request;
  request.config_path = config;
  request.output_path = dir + "/result.yaml";
  CalibrationOutcome out = Calibrate(request, nullptr);
  std::filesystem::remove_all(dir);
  return out;
}

static Eigen::Matrix3d BlockMatrix(const Eigen::VectorXd& theta, int offset) {
  Eigen::Matrix3d m;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) m(r, c) = theta[offset + 3 * r + c];
  }
  return m;
}

Calibration Estimate(const CalibrationOutcome& out) {
  Calibration c;
  c.D = BlockMatrix(out.theta, kGainOffset);
  c.b_a = out.theta.segment<3>(kAccBiasOffset);
  c.G = BlockMatrix(out.theta, kGyroGainOffset);
  c.b_g = out.theta.segment<3>(kGyroBiasOffset);
  return c;
}

// Noise s.d. of one sample (from the estimate's covariances), per axis.
static Eigen::Vector3d AccNoiseSd(const CalibrationOutcome& out) {
  return CovarianceFromCholesky<3>(out.theta.data() + accgyro::kAccNoiseLogSdOffset,
                                   out.theta.data() + accgyro::kAccNoiseOffdiagOffset)
      .diagonal()
      .cwiseSqrt();
}
Eigen::Vector3d GyroNoiseSd(const CalibrationOutcome& out) {
  return CovarianceFromCholesky<3>(out.theta.data() + accgyro::kGyroNoiseLogSdOffset,
                                   out.theta.data() + accgyro::kGyroNoiseOffdiagOffset)
      .diagonal()
      .cwiseSqrt();
}

double StdErr(const CalibrationOutcome& out, int index) {
  const std::vector<int> free = out.problem->layout().FreeIndices();
  for (std::size_t i = 0; i < free.size(); ++i) {
    if (free[i] == index) return std::sqrt(out.covariance(i, i));
  }
  return 0.0;
}

std::vector<std::vector<SampleRange>> Rests(const Sequence& log) {
  std::vector<std::vector<SampleRange>> out;
  for (const SampleRange& part : log.parts) {
    out.push_back(DetectStationary(log, part, StationaryOptions()).segments);
  }
  return out;
}

Eigen::Vector3d MeanAcc(const Sequence& log, const SampleRange& r) {
  Eigen::Vector3d m = Eigen::Vector3d::Zero();
  for (int k = r.begin; k < r.end; ++k) m += log.acc[k];
  return m / r.size();
}

// RMS deviation from g of the calibrated norm of each rest's mean
// accelerometer reading, D^-1 (mean - b_a). Averaging within a rest removes
// most of the noise, so what is left is calibration error, which differs
// between poses.
static double NormSpread(const Sequence& log, const Calibration& c, double g) {
  const Eigen::Matrix3d D_inv = c.D.inverse();
  double sum = 0.0;
  int n = 0;
  for (const auto& part : Rests(log)) {
    for (const SampleRange& r : part) {
      sum += std::pow((D_inv * (MeanAcc(log, r) - c.b_a)).norm() - g, 2);
      ++n;
    }
  }
  return std::sqrt(sum / n);
}

// What the noise alone leaves of that spread: the RMS over rests of the s.d.
// of a rest mean's norm, sqrt(u' Sigma_a u / n), with the per-sample
// accelerometer noise s.d. `sd` (per axis) and u the rest's direction.
static double NormNoise(const Sequence& log, const Eigen::Vector3d& sd) {
  double sum = 0.0;
  int n = 0;
  for (const auto& part : Rests(log)) {
    for (const SampleRange& r : part) {
      const Eigen::Vector3d u = MeanAcc(log, r).normalized();
      sum += u.cwiseProduct(sd).squaredNorm() / r.size();
      ++n;
    }
  }
  return std::sqrt(sum / n);
}

// How well the gyroscope carries the tilt from one rest to the next: for
// every pair of consecutive rests of a part, the calibrated gravity direction
// of the first, turned by the calibrated gyroscope G^-1 (y_g - b_g)
// integrated over the move between them, against the calibrated gravity
// direction of the second. RMS angle over the moves (rad). Yaw does not
// enter: this checks exactly what the accelerometer can see.
static double TiltTransferError(const Sequence& log, const Calibration& c) {
  const Eigen::Matrix3d D_inv = c.D.inverse(), G_inv = c.G.inverse();
  auto up = [&](const SampleRange& r) { return (D_inv * (MeanAcc(log, r) - c.b_a)).normalized(); };
  double sum = 0.0;
  int moves = 0;
  for (const auto& rests : Rests(log)) {
    for (std::size_t i = 0; i + 1 < rests.size(); ++i) {
      Quat<double> q = Quat<double>::Identity();  // body at the end of rest i -> body now
      for (int k = rests[i].end - 1; k < rests[i + 1].begin; ++k) {
        const Vec3<double> omega = G_inv * (log.gyro[k] - c.b_g);
        q = accgyro::Normalized<double>(q * ExpQuat<double>(omega * (log.t[k + 1] - log.t[k])));
      }
      const Eigen::Vector3d predicted = RotationMatrix<double>(q).transpose() * up(rests[i]);
      sum += std::pow(std::acos(std::clamp(predicted.dot(up(rests[i + 1])), -1.0, 1.0)), 2);
      ++moves;
    }
  }
  return std::sqrt(sum / std::max(1, moves));
}

// What every recording must show, whoever calibrated it. The calibrated
// norm at rest is g to better than one accelerometer sample's noise s.d.
// (the calibration error is invisible in any single sample), at most a
// fifth of the raw spread, and no worse than the peer's calibration up to
// twice the noise left in a rest mean. With a measured tilt, the calibrated
// gyroscope carries the tilt between rests at least twice as well as
// without its gain (G = I, the bias corrected) and better than the peer's
// calibration. And both figures stay below kMeasuredFactor times what this
// release measured (`measured`, from the test's table). Prints the numbers
// the "Real recordings" section of docs/results.md quotes.
//
// The calibration is deterministic, so the factor is room for a change of
// the model, not for noise: 1.2 lets the figures grow by a fifth (they are
// 0.0011-0.0056 m/s^2 and 0.052-0.41 deg over the six logs), where the
// claims above alone let them grow by 1.5-3.5 times (the rest norms: the
// peer's plus twice the rest-mean noise binds) and 1.07-3.0 times (the tilt).
constexpr double kMeasuredFactor = 1.2;

void ExpectPhysicallyCalibrated(const CalibrationOutcome& out,
                                const Calibration& peer,
                                double g,
                                const Measured& measured) {
  const bool check_gyro = measured.tilt_deg > 0.0;
  const Sequence& log = *out.log;
  const Calibration ours = Estimate(out);
  const Calibration raw;              // D = I, b_a = 0
  Calibration gyro_bias_only = ours;  // our accelerometer, the gyroscope without its gain
  gyro_bias_only.G.setIdentity();
  const Eigen::Vector3d sd_a = AccNoiseSd(out);
  const double raw_spread = NormSpread(log, raw, g), our_spread = NormSpread(log, ours, g);
  const double peer_spread = NormSpread(log, peer, g), noise = NormNoise(log, sd_a);
  std::printf(
      "%s: RMS deviation of the rest norms from g: raw %.4f, pemcal %.4f, peer %.4f "
      "m/s^2 (noise of a rest mean %.4f, of a sample %.4f)\n",
      log.source.c_str(),
      raw_spread,
      our_spread,
      peer_spread,
      noise,
      sd_a.minCoeff());
  EXPECT_LT(our_spread, sd_a.minCoeff());
  EXPECT_LT(our_spread, peer_spread + 2.0 * noise);
  EXPECT_LT(our_spread, 0.2 * raw_spread);
  EXPECT_LT(our_spread, kMeasuredFactor * measured.spread);
  if (!check_gyro) return;
  const double raw_tilt = TiltTransferError(log, gyro_bias_only);
  const double our_tilt = TiltTransferError(log, ours);
  const double peer_tilt = TiltTransferError(log, peer);
  std::printf(
      "%s: tilt carried from rest to rest, RMS error: gyroscope gain I %.3f, pemcal %.3f, "
      "peer %.3f deg\n",
      log.source.c_str(),
      raw_tilt / kDeg,
      our_tilt / kDeg,
      peer_tilt / kDeg);
  EXPECT_LT(our_tilt, 0.5 * raw_tilt);
  EXPECT_LT(our_tilt, peer_tilt);
  EXPECT_LT(our_tilt / kDeg, kMeasuredFactor * measured.tilt_deg);
}

}  // namespace real_recordings
}  // namespace pemcal
