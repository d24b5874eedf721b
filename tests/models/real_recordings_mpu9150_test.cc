// The real recordings of the MPU-9150 units #2-#5 (data/mikoff_mpu9150): each
// calibrates with its config in configs/real/, passes the checks of
// real_recordings.cc and agrees with the authors' published table.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "apps/pemcal/commands.h"
#include "framework/rotation.h"
#include "models/accgyro/accgyro_filter.h"
#include "tests/models/real_recordings.h"

namespace pemcal {
namespace real_recordings {
namespace {

using accgyro::kAccBiasOffset;
using accgyro::kGainOffset;
using accgyro::kGyroBiasOffset;
using accgyro::kGyroGainOffset;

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
  Measured measured;  ///< by this release: rest-norm spread (m/s^2), tilt error (deg)
};
const MikovUnit kMikovUnits[] = {
    {"configs/real/mpu9150_imu1.yaml",
     {0.471, 0.482, 0.932},
     {-0.284, -0.01, 0.145},
     {0.09, 0.07, 0.338},
     {0.007, 0.26, -0.179},
     {-0.639, 0.21, 0.262},
     {-0.573, 1.089, 0.286},
     {-0.565, 0.013, 0.069},
     {0.003328, 0.05308}},
    {"configs/real/mpu9150_imu2.yaml",
     {0.382, 0.355, 0.78},
     {0.26, -0.012, 0.282},
     {0.096, 0.008, -0.045},
     {-0.058, 0.277, 0.242},
     {0.15, -0.072, 0.876},
     {0.573, -0.344, 1.261},
     {0.142, -0.482, -0.079},
     {0.005593, 0.06046}},
    {"configs/real/mpu9150_imu3.yaml",
     {0.263, 0.448, 0.721},
     {-0.009, -0.028, -0.104},
     {0.065, 0.092, -0.009},
     {0.227, 0.599, 0.308},
     {-0.105, 0.025, 0.072},
     {-1.261, 1.031, 4.813},
     {-0.102, -0.129, 0.015},
     {0.004993, 0.05234}},
    {"configs/real/mpu9150_imu4.yaml",
     {0.251, 0.286, 0.804},
     {0.056, 0.0, 0.191},
     {0.07, 0.036, 0.182},
     {0.226, 0.57, 0.853},
     {0.08, 0.178, 0.497},
     {-1.031, 0.401, 1.432},
     {0.077, -0.223, 0.075},
     {0.003795, 0.05172}},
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
// and neither model has the term. Measured over the four units: the
// largest difference is 0.69 (D), 0.57 (b_a), 0.72 (G's diagonal) and 0.47
// (b_g) of its bound; the rest norms and the tilt of each unit (its
// `measured`, from the table) are bounded at 1.2 times the measured ones
// (real_recordings.cc).
TEST_P(RealRecordingsMpu9150, AgreesWithThePublishedTable) {
  const MikovUnit& unit = kMikovUnits[GetParam()];
  const CalibrationOutcome out = CalibrateConfig(unit.config);
  ASSERT_EQ(out.summary.termination, TerminationType::kConverged);
  EXPECT_TRUE(out.identifiability.identifiable);
  const Calibration ours = Estimate(out), peer = MikovCalibration(unit);
  ExpectPhysicallyCalibrated(out, peer, 9.81, unit.measured);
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

}  // namespace
}  // namespace real_recordings
}  // namespace pemcal
