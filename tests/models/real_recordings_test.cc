// The real recordings in data/ besides MPU-9150 unit #1 (which
// accgyro_real_data_test.cc covers): each calibrates with its config in
// configs/real/; its calibrated accelerometer norm at rest is close to g; its
// calibrated gyroscope carries the tilt from one rest to the next; and its
// estimates agree with the published or peer result of its PROVENANCE.md,
// converted to pemcal's model y_a = D f + b_a, y_g = G omega + b_g.
//
// The peer results are applied to the same rests and moves as ours, so each
// test also shows that our calibration explains the recording at least as
// well as the peer's does.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "apps/pemcal/commands.h"
#include "framework/rotation.h"
#include "framework/stationary.h"
#include "models/accgyro/accgyro_filter.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

using accgyro::kAccBiasOffset;
using accgyro::kGainOffset;
using accgyro::kGyroBiasOffset;
using accgyro::kGyroGainOffset;

constexpr double kDeg = M_PI / 180.0;

CalibrationOutcome CalibrateConfig(const std::string& config) {
  const std::string dir = testing::MakeTempDir("real_recordings");
  CalibrateRequest request;
  request.config_path = config;
  request.output_path = dir + "/result.yaml";
  CalibrationOutcome out = Calibrate(request, nullptr);
  std::filesystem::remove_all(dir);
  return out;
}

Eigen::Matrix3d BlockMatrix(const Eigen::VectorXd& theta, int offset) {
  Eigen::Matrix3d m;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) m(r, c) = theta[offset + 3 * r + c];
  }
  return m;
}

// A calibration in pemcal's model: y_a = D f + b_a, y_g = G omega + b_g.
struct Calibration {
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  Eigen::Vector3d b_a = Eigen::Vector3d::Zero();
  Eigen::Matrix3d G = Eigen::Matrix3d::Identity();
  Eigen::Vector3d b_g = Eigen::Vector3d::Zero();
};

Calibration Estimate(const CalibrationOutcome& out) {
  Calibration c;
  c.D = BlockMatrix(out.theta, kGainOffset);
  c.b_a = out.theta.segment<3>(kAccBiasOffset);
  c.G = BlockMatrix(out.theta, kGyroGainOffset);
  c.b_g = out.theta.segment<3>(kGyroBiasOffset);
  return c;
}

// Noise s.d. of one sample (from the estimate's covariances), per axis.
Eigen::Vector3d AccNoiseSd(const CalibrationOutcome& out) {
  return CovarianceFromCholesky<3>(out.theta.data() + accgyro::kAccNoiseLogSdOffset,
                                                 out.theta.data() + accgyro::kAccNoiseOffdiagOffset)
      .diagonal()
      .cwiseSqrt();
}
Eigen::Vector3d GyroNoiseSd(const CalibrationOutcome& out) {
  return CovarianceFromCholesky<3>(
             out.theta.data() + accgyro::kGyroNoiseLogSdOffset,
             out.theta.data() + accgyro::kGyroNoiseOffdiagOffset)
      .diagonal()
      .cwiseSqrt();
}

// Standard error (inverse Fisher information) of theta[index]; 0 when fixed.
double StdErr(const CalibrationOutcome& out, int index) {
  const std::vector<int> free = out.problem->layout().FreeIndices();
  for (std::size_t i = 0; i < free.size(); ++i) {
    if (free[i] == index) return std::sqrt(out.covariance(i, i));
  }
  return 0.0;
}

// Every rest of every part (the default detector, as in the configs).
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
double NormSpread(const Sequence& log, const Calibration& c, double g) {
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
double NormNoise(const Sequence& log, const Eigen::Vector3d& sd) {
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
double TiltTransferError(const Sequence& log, const Calibration& c) {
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
// twice the noise left in a rest mean. With `check_gyro`, the calibrated
// gyroscope carries the tilt between rests at least twice as well as
// without its gain (G = I, the bias corrected) and better than the peer's
// calibration. Prints the numbers the "Real recordings" section of
// docs/results.md quotes.
void ExpectPhysicallyCalibrated(const CalibrationOutcome& out,
                                const Calibration& peer,
                                double g,
                                bool check_gyro) {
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
}

// imu_tk's result on the Xsens log (data/imu_tk_xsens/PROVENANCE.md), in
// counts: calibrated = T K (raw - b). The log holds y = k (raw - 32768), so
// in pemcal's model D = (T K / k)^-1, b_a = k (b - 32768), and likewise G,
// b_g with the gyroscope's k.
Calibration ImuTkXsens() {
  const double k_acc = 0.0025, k_gyro = 0.0002, mid = 32768.0;
  Eigen::Matrix3d T_a, T_g;
  T_a << 1, -0.0033593, -0.00890639, 0, 1, -0.0213341, 0, 0, 1;
  T_g << 1, 0.00593634, 0.00111101, 0.00808812, 1, -0.0535569, 0.0253067, -0.0025513, 1;
  const Eigen::Vector3d K_a(0.00241278, 0.00242712, 0.00241168);
  const Eigen::Vector3d K_g(0.000209295, 0.000209899, 0.000209483);
  Calibration c;
  c.D = (T_a * (K_a / k_acc).asDiagonal()).inverse();
  c.b_a = k_acc * (Eigen::Vector3d(33124.2, 33275.2, 32364.4).array() - mid).matrix();
  c.G = (T_g * (K_g / k_gyro).asDiagonal()).inverse();
  c.b_g = k_gyro * (Eigen::Vector3d(32777.1, 32459.8, 32511.8).array() - mid).matrix();
  return c;
}

// Bounds: 4 s.d. of the difference of two estimates of our quality (imu_tk
// fits the same 40 poses, and publishes no uncertainty), i.e. 4 sqrt(2)
// times our largest standard error of the block, plus the rounding of
// imu_tk's printed bias (0.05 counts).
TEST(RealRecordings, XsensAgreesWithImuTk) {
  const CalibrationOutcome out = CalibrateConfig("configs/real/xsens.yaml");
  ASSERT_EQ(out.summary.termination, TerminationType::kConverged);
  EXPECT_TRUE(out.identifiability.identifiable);
  const Calibration ours = Estimate(out), peer = ImuTkXsens();
  ExpectPhysicallyCalibrated(out, peer, 9.81744, true);
  double se_D = 0.0, se_G = 0.0, se_b = 0.0;
  for (int i = 0; i < 9; ++i) {
    se_D = std::max(se_D, StdErr(out, kGainOffset + i));
    se_G = std::max(se_G, StdErr(out, kGyroGainOffset + i));
  }
  for (int i = 0; i < 3; ++i) se_b = std::max(se_b, StdErr(out, kAccBiasOffset + i));
  const double k = 4.0 * std::sqrt(2.0);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(ours.D(r, c), peer.D(r, c), k * se_D) << "D " << r << c;
      EXPECT_NEAR(ours.G(r, c), peer.G(r, c), k * se_G) << "G " << r << c;
    }
    EXPECT_NEAR(ours.b_a[r], peer.b_a[r], k * se_b + 0.05 * 0.0025) << "b_a " << r;
  }
  // The gyroscope bias is not constant over the 512 s: imu_tk takes the mean
  // of the initial 50 s rest, pemcal's estimate rests on all 40 rests. The
  // difference is within a few times the scatter of the rest means.
  const Sequence& log = *out.log;
  const std::vector<SampleRange> rests = Rests(log)[0];
  Eigen::Vector3d scatter = Eigen::Vector3d::Zero();
  for (const SampleRange& r : rests) {
    Eigen::Vector3d m = Eigen::Vector3d::Zero();
    for (int j = r.begin; j < r.end; ++j) m += log.gyro[j];
    scatter += (m / r.size() - ours.b_g).cwiseAbs2();
  }
  scatter = (scatter / rests.size()).cwiseSqrt();
  std::printf(
      "gyroscope bias: pemcal %.5f %.5f %.5f, imu_tk %.5f %.5f %.5f, scatter of the %zu "
      "rest means %.5f %.5f %.5f rad/s\n",
      ours.b_g[0],
      ours.b_g[1],
      ours.b_g[2],
      peer.b_g[0],
      peer.b_g[1],
      peer.b_g[2],
      rests.size(),
      scatter[0],
      scatter[1],
      scatter[2]);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(ours.b_g[i], peer.b_g[i], 4.0 * scatter[i]) << i;
}

// The authors' table for the five MPU-9150 units (data/mikoff_mpu9150/
// PROVENANCE.md), as printed: scale errors s (%), non-orthogonalities m
// (deg), biases b (accelerometer m/s^2, gyroscope deg/s), and the
// gyroscope-to-accelerometer misalignment eps (deg). Their model (the
// repository's code/imu_model.py): measured = M true + b with
// M = [[1 + s_x, m_xy, m_xz], [0, 1 + s_y, m_yz], [0, 0, 1 + s_z]], and the
// gyroscope reads (I + [eps]x) (M_g omega + b_g) in the accelerometer's
// frame. So with pemcal's frame gauge (D upper triangular when G is free):
// D = M_a, b_a as printed, G = (I + [eps]x) M_g and b_g = (I + [eps]x) b.
struct MikovUnit {
  const char* config;
  double s_a[3], m_a[3], b_a[3];  // m: yz, xy, xz
  double s_g[3], m_g[3], b_g[3], eps[3];
};
const MikovUnit kMikovUnits[] = {
    {"configs/real/mpu9150_imu1.yaml",
     {0.471, 0.482, 0.932},
     {-0.284, -0.01, 0.145},
     {0.09, 0.07, 0.338},
     {0.007, 0.26, -0.179},
     {-0.639, 0.21, 0.262},
     {-0.573, 1.089, 0.286},
     {-0.565, 0.013, 0.069}},
    {"configs/real/mpu9150_imu2.yaml",
     {0.382, 0.355, 0.78},
     {0.26, -0.012, 0.282},
     {0.096, 0.008, -0.045},
     {-0.058, 0.277, 0.242},
     {0.15, -0.072, 0.876},
     {0.573, -0.344, 1.261},
     {0.142, -0.482, -0.079}},
    {"configs/real/mpu9150_imu3.yaml",
     {0.263, 0.448, 0.721},
     {-0.009, -0.028, -0.104},
     {0.065, 0.092, -0.009},
     {0.227, 0.599, 0.308},
     {-0.105, 0.025, 0.072},
     {-1.261, 1.031, 4.813},
     {-0.102, -0.129, 0.015}},
    {"configs/real/mpu9150_imu4.yaml",
     {0.251, 0.286, 0.804},
     {0.056, 0.0, 0.191},
     {0.07, 0.036, 0.182},
     {0.226, 0.57, 0.853},
     {0.08, 0.178, 0.497},
     {-1.031, 0.401, 1.432},
     {0.077, -0.223, 0.075}},
};

Eigen::Matrix3d MikovM(const double s[3], const double m[3]) {
  Eigen::Matrix3d M;
  M << 1 + s[0] / 100, m[1] * kDeg, m[2] * kDeg, 0, 1 + s[1] / 100, m[0] * kDeg, 0, 0,
      1 + s[2] / 100;
  return M;
}

Calibration MikovCalibration(const MikovUnit& u) {
  const Eigen::Matrix3d R = Eigen::Matrix3d::Identity() +
                            Skew<double>(Eigen::Vector3d(u.eps[0], u.eps[1], u.eps[2]) * kDeg);
  Calibration c;
  c.D = MikovM(u.s_a, u.m_a);
  c.b_a = Eigen::Vector3d(u.b_a[0], u.b_a[1], u.b_a[2]);
  c.G = R * MikovM(u.s_g, u.m_g);
  c.b_g = R * Eigen::Vector3d(u.b_g[0], u.b_g[1], u.b_g[2]) * kDeg;
  return c;
}

class RealRecordingsMpu9150 : public ::testing::TestWithParam<int> {};

// Accelerometer bounds: 4 s.d. of the difference of two estimates of our
// quality (the authors fit the same standstills and publish no
// uncertainty), 4 sqrt(2) times our largest standard error of the block,
// plus the table's rounding. The gyroscope is looser: the authors fit it
// second, from roll and pitch at the end of each move with their
// accelerometer calibration held fixed, and the two fits differ by more
// than either's statistics (up to 0.37 points on unit #2's z scale). Which
// one fits the data better is what ExpectPhysicallyCalibrated checks: the
// tilt carried from rest to rest. The values themselves must agree to a
// sixth of the +-3 % scale-factor tolerance of the gyroscope's product
// specification (the MPU-6050's, which the MPU-9150 contains), and the
// biases to 0.1 deg/s, the gyroscope's typical linear-acceleration
// sensitivity per g: a rest reading depends on the pose by about that much,
// and neither model has the term.
TEST_P(RealRecordingsMpu9150, AgreesWithThePublishedTable) {
  const MikovUnit& unit = kMikovUnits[GetParam()];
  const CalibrationOutcome out = CalibrateConfig(unit.config);
  ASSERT_EQ(out.summary.termination, TerminationType::kConverged);
  EXPECT_TRUE(out.identifiability.identifiable);
  const Calibration ours = Estimate(out), peer = MikovCalibration(unit);
  ExpectPhysicallyCalibrated(out, peer, 9.81, true);
  double se_D = 0.0, se_b = 0.0;
  for (int i = 0; i < 9; ++i) se_D = std::max(se_D, StdErr(out, kGainOffset + i));
  for (int i = 0; i < 3; ++i) se_b = std::max(se_b, StdErr(out, kAccBiasOffset + i));
  const double k = 4.0 * std::sqrt(2.0);
  for (int r = 0; r < 3; ++r) {
    for (int c = r; c < 3; ++c) {
      EXPECT_NEAR(ours.D(r, c), peer.D(r, c), k * se_D + 1e-5) << "D " << r << c;
    }
    EXPECT_NEAR(ours.b_a[r], peer.b_a[r], k * se_b + 0.0005) << "b_a " << r;
    EXPECT_NEAR(ours.G(r, r), peer.G(r, r), 0.005) << "G " << r << r;
    EXPECT_NEAR(ours.b_g[r], peer.b_g[r], 0.1 * kDeg) << "b_g " << r;
  }
  const Eigen::Matrix3d& D = ours.D;
  const Eigen::Matrix3d& G = ours.G;
  const Eigen::Vector3d eps(G(2, 1), -G(2, 0), G(1, 0));  // G = (I + [eps]x) M_g, first order
  std::printf(
      "unit #%d accelerometer: s %.3f %.3f %.3f %%, m_yz m_xy m_xz %.3f %.3f %.3f deg, "
      "b %.3f %.3f %.3f m/s^2\n",
      GetParam() + 2,
      100 * (D(0, 0) - 1),
      100 * (D(1, 1) - 1),
      100 * (D(2, 2) - 1),
      D(1, 2) / kDeg,
      D(0, 1) / kDeg,
      D(0, 2) / kDeg,
      ours.b_a[0],
      ours.b_a[1],
      ours.b_a[2]);
  std::printf(
      "unit #%d gyroscope: s %.3f %.3f %.3f %%, m_yz m_xy m_xz %.3f %.3f %.3f deg, "
      "b %.3f %.3f %.3f deg/s, eps %.3f %.3f %.3f deg\n",
      GetParam() + 2,
      100 * (G(0, 0) - 1),
      100 * (G(1, 1) - 1),
      100 * (G(2, 2) - 1),
      (G(1, 2) + eps[0]) / kDeg,
      (G(0, 1) + eps[2]) / kDeg,
      (G(0, 2) - eps[1]) / kDeg,
      ours.b_g[0] / kDeg,
      ours.b_g[1] / kDeg,
      ours.b_g[2] / kDeg,
      eps[0] / kDeg,
      eps[1] / kDeg,
      eps[2] / kDeg);
}

INSTANTIATE_TEST_SUITE_P(Units2To5, RealRecordingsMpu9150, ::testing::Range(0, 4));

// imucal's FerrarisCalibration of its annotated session
// (data/imucal_annotated/PROVENANCE.md), in a.u.:
// a = R_a^-1 K_a^-1 (raw - b_a), omega = R_g^-1 K_g^-1 (raw - K_ga a - b_g).
// The log holds y_a = c raw, y_g = c_g raw, so D = c K_a R_a, b_a = c b_a,
// and the gyroscope reads c_g (b_g + K_ga a) at rest.
constexpr double kImucalAcc = 9.80665 / 2048.0;      // m/s^2 per a.u.
constexpr double kImucalGyro = M_PI / 180.0 / 16.4;  // rad/s per a.u.

Calibration ImucalFerraris() {
  Eigen::Matrix3d R_a;
  R_a << 0.9999125214309234, 0.007122056140390757, -0.011145662922687352,  //
      -0.007947378455060604, 0.9996887358297629, 0.023648903373787954,     //
      0.021342900724016442, -0.010781879507682177, 0.9997140749549175;
  const Eigen::Vector3d K_a(208.54567263762615, 208.0011341167055, 214.78455364603022);
  Calibration c;
  c.D = kImucalAcc * K_a.asDiagonal() * R_a;
  c.b_a = kImucalAcc * Eigen::Vector3d(-6.018868019671572, -48.287874016760156, -28.96636637224333);
  c.b_g = kImucalGyro * Eigen::Vector3d(1.960686204431737, -4.472837741243746, -3.6511794138670477);
  return c;
}

Eigen::Vector3d ImucalGyroAtRest(const Eigen::Vector3d& a) {
  Eigen::Matrix3d K_ga;
  K_ga << 0.0022926499308660976, -0.016134632407810497, 0.018465435717563698,  //
      0.013873705024757028, 0.005443610335094903, -0.008812480865044459,       //
      -0.00925910567448679, 0.008506306471459087, -0.003935382156556474;
  return ImucalFerraris().b_g + kImucalGyro * K_ga * a;
}

// The session's frames differ: imucal's D is relative to the poses (the
// housing), pemcal's to the gyroscope, so only frame-free quantities
// compare: the length of each row of D (the axis' scale) and the biases.
// D's off-diagonal entries rest on the small tilts of the turns about the
// vertical only (config comment) and the gyroscope gain is not estimated.
// Bounds as for the other logs: 4 sqrt(2) times our largest standard error
// (of D's diagonal, of b_a); for the gyroscope bias, both are rest means:
// ours of the first pose, 4 sqrt(2) times its noise s.d./sqrt(n).
TEST(RealRecordings, ImucalFerrarisSessionAgreesOnScalesAndBiases) {
  const CalibrationOutcome out = CalibrateConfig("configs/real/imucal_ferraris.yaml");
  ASSERT_EQ(out.summary.termination, TerminationType::kConverged);
  EXPECT_TRUE(out.identifiability.identifiable);
  ASSERT_EQ(out.log->parts.size(), 9u);  // the 10 s jumps split the nine annotated parts
  const Calibration ours = Estimate(out), peer = ImucalFerraris();
  ExpectPhysicallyCalibrated(out, peer, 9.81, false);
  double se_d = 0.0, se_b = 0.0;
  for (int i = 0; i < 3; ++i) {
    se_d = std::max(se_d, StdErr(out, kGainOffset + 4 * i));
    se_b = std::max(se_b, StdErr(out, kAccBiasOffset + i));
  }
  const double k = 4.0 * std::sqrt(2.0);
  const Sequence& log = *out.log;
  const SampleRange first = Rests(log)[0].front();
  const Eigen::Vector3d a_first = peer.D.inverse() * (MeanAcc(log, first) - peer.b_a);
  const Eigen::Vector3d bg_peer = ImucalGyroAtRest(a_first), sd_g = GyroNoiseSd(out);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(ours.D.row(i).norm(), peer.D.row(i).norm(), k * se_d) << "scale " << i;
    EXPECT_NEAR(ours.b_a[i], peer.b_a[i], k * se_b) << "b_a " << i;
    EXPECT_NEAR(ours.b_g[i], bg_peer[i], k * sd_g[i] / std::sqrt(first.size())) << "b_g " << i;
  }
  std::printf(
      "scales |row of D| - 1: pemcal %.3f %.3f %.3f %%, imucal %.3f %.3f %.3f %%; "
      "b_a pemcal %.4f %.4f %.4f, imucal %.4f %.4f %.4f m/s^2; b_g pemcal %.5f %.5f %.5f, "
      "imucal %.5f %.5f %.5f rad/s\n",
      100 * (ours.D.row(0).norm() - 1),
      100 * (ours.D.row(1).norm() - 1),
      100 * (ours.D.row(2).norm() - 1),
      100 * (peer.D.row(0).norm() - 1),
      100 * (peer.D.row(1).norm() - 1),
      100 * (peer.D.row(2).norm() - 1),
      ours.b_a[0],
      ours.b_a[1],
      ours.b_a[2],
      peer.b_a[0],
      peer.b_a[1],
      peer.b_a[2],
      ours.b_g[0],
      ours.b_g[1],
      ours.b_g[2],
      bg_peer[0],
      bg_peer[1],
      bg_peer[2]);
}

}  // namespace
}  // namespace pemcal
