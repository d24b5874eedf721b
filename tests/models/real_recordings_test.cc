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
//
// The MPU-9150 units #2-#5 are in real_recordings_mpu9150_test.cc, the
// shared checks in real_recordings.cc.
#include "tests/models/real_recordings.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "apps/pemcal/commands.h"
#include "framework/rotation.h"
#include "models/accgyro/accgyro_filter.h"

namespace pemcal {
namespace real_recordings {
namespace {

using accgyro::kAccBiasOffset;
using accgyro::kGainOffset;
using accgyro::kGyroBiasOffset;
using accgyro::kGyroGainOffset;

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
// imu_tk's printed bias (0.05 counts). Measured: the largest difference is
// 0.71 (D), 0.60 (G) and 0.83 (b_a) of its bound, and the gyroscope bias's
// 0.34 of its own (below). The rest norms and the tilt: measured 0.001079
// m/s^2 and 0.4092 deg, bounded at 1.2 times that (real_recordings.cc).
TEST(RealRecordings, XsensAgreesWithImuTk) {
  const CalibrationOutcome out = CalibrateConfig("configs/real/xsens.yaml");
  ASSERT_EQ(out.summary.termination, TerminationType::kConverged);
  EXPECT_TRUE(out.identifiability.identifiable);
  const Calibration ours = Estimate(out), peer = ImuTkXsens();
  ExpectPhysicallyCalibrated(out, peer, 9.81744, {0.001079, 0.4092});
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
// ours of the first pose, 4 sqrt(2) times its noise s.d./sqrt(n). Measured:
// the largest difference is 0.70 (scales), 0.47 (b_a) and 0.13 (b_g: two
// means of nearly the same samples) of its bound. The rest norms: measured
// 0.004074 m/s^2, bounded at 1.2 times that (real_recordings.cc).
TEST(RealRecordings, ImucalFerrarisSessionAgreesOnScalesAndBiases) {
  const CalibrationOutcome out = CalibrateConfig("configs/real/imucal_ferraris.yaml");
  ASSERT_EQ(out.summary.termination, TerminationType::kConverged);
  EXPECT_TRUE(out.identifiability.identifiable);
  ASSERT_EQ(out.log->parts.size(), 9u);  // the 10 s jumps split the nine annotated parts
  const Calibration ours = Estimate(out), peer = ImucalFerraris();
  ExpectPhysicallyCalibrated(out, peer, 9.81, {0.004074, 0.0});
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
}  // namespace real_recordings
}  // namespace pemcal
