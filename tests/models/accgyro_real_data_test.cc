// The bundled real log (an MPU-9150, data/mikoff_mpu9150) calibrates, and its
// calibrated norm at rest is closer to g than the raw one.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <vector>

#include "apps/pemcal/commands.h"
#include "framework/stationary.h"
#include "models/accgyro/accgyro_filter.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

// Standard error (inverse Fisher information) of theta[index]; 0 when fixed.
double StdErr(const CalibrationOutcome& out, int index) {
  const std::vector<int> free = out.problem->layout().FreeIndices();
  for (std::size_t i = 0; i < free.size(); ++i) {
    if (free[i] == index) return std::sqrt(out.covariance(i, i));
  }
  return 0.0;
}

// The authors' table for this unit (#1, PROVENANCE.md): accelerometer scale
// errors 0.363, 0.315, 0.647 %, biases 0.103, 0.097, 0.344 m/s^2. Their
// model and procedure differ and they publish no uncertainty, so as in
// real_recordings_test.cc each entry must agree to 4 s.d. of the difference
// of two estimates of our quality, 4 sqrt(2) times our standard error of it,
// plus the table's rounding (0.005 points, 0.0005 m/s^2). Prints the
// differences in standard errors; measured at most 0.47 s.e. on the scales
// and 2.1 on the biases (b_x, with the default and the joint config), so the
// bound is 2.7 times the largest.
void ExpectAgreesWithTheAuthorsAccelerometer(const CalibrationOutcome& out) {
  const Eigen::Matrix3d D = accgyro::GainOf(out.theta);
  const Eigen::Vector3d b = out.theta.segment<3>(accgyro::kAccBiasOffset);
  const Eigen::Vector3d scale_peer(0.00363, 0.00315, 0.00647), bias_peer(0.103, 0.097, 0.344);
  const double k = 4.0 * std::sqrt(2.0);
  for (int i = 0; i < 3; ++i) {
    const double se_d = StdErr(out, accgyro::kGainOffset + 4 * i);
    const double se_b = StdErr(out, accgyro::kAccBiasOffset + i);
    std::printf(
        "axis %d: scale - authors' %.5f (%.2f s.e.), bias - authors' %.5f m/s^2 (%.2f s.e.)\n",
        i,
        D(i, i) - 1.0 - scale_peer[i],
        (D(i, i) - 1.0 - scale_peer[i]) / se_d,
        b[i] - bias_peer[i],
        (b[i] - bias_peer[i]) / se_b);
    ASSERT_GT(se_d, 0.0);
    ASSERT_GT(se_b, 0.0);
    EXPECT_NEAR(D(i, i) - 1.0, scale_peer[i], k * se_d + 5e-5) << "axis " << i;
    EXPECT_NEAR(b[i], bias_peer[i], k * se_b + 5e-4) << "axis " << i;
  }
}

TEST(AccGyroRealData, BundledLogCalibratesAndImprovesTheNormAtRest) {
  const std::string dir = testing::MakeTempDir("real");
  CalibrateRequest request;
  request.config_path = "configs/accgyro.yaml";
  request.output_path = dir + "/result.yaml";
  request.report_path = dir + "/report.html";  // not the config's, in results/
  const CalibrationOutcome out = Calibrate(request, nullptr);
  ASSERT_EQ(out.summary.termination, TerminationType::kConverged) << out.summary.BriefReport();
  EXPECT_EQ(out.summary.termination, TerminationType::kConverged);
  EXPECT_TRUE(std::filesystem::exists(*request.output_path));

  const double g = 9.81;
  const Eigen::Matrix3d D = accgyro::GainOf(out.theta);
  const Eigen::Vector3d b = out.theta.segment<3>(accgyro::kAccBiasOffset);
  const Eigen::Matrix3d D_inv = D.inverse();
  const Sequence& log = *out.log;
  const StationaryResult rest = DetectStationary(log, log.parts[0], StationaryOptions());
  ASSERT_GE(rest.segments.size(), 10u);
  // Per-rest mean norms: averaging within a rest removes the noise, so what
  // is left is the calibration error, which differs between poses.
  double raw_dev = 0.0, cal_dev = 0.0;
  for (const auto& seg : rest.segments) {
    Eigen::Vector3d raw = Eigen::Vector3d::Zero();
    for (int k = seg.begin; k < seg.end; ++k) raw += log.acc[k];
    raw /= seg.size();
    raw_dev += std::pow(raw.norm() - g, 2);
    cal_dev += std::pow((D_inv * (raw - b)).norm() - g, 2);
  }
  raw_dev = std::sqrt(raw_dev / rest.segments.size());
  cal_dev = std::sqrt(cal_dev / rest.segments.size());
  std::printf("RMS deviation of |a| from g over %zu rests: raw %.4f, calibrated %.4f m/s^2\n",
              rest.segments.size(),
              raw_dev,
              cal_dev);
  // Measured: calibrated 0.0049 m/s^2 (0.023 of the raw 0.209). The
  // calibration is deterministic: 1.2 times the measured value is room for a
  // change of the model, not for noise.
  EXPECT_LT(cal_dev, 0.5 * raw_dev);
  EXPECT_LT(cal_dev, 1.2 * 0.0049);
  ExpectAgreesWithTheAuthorsAccelerometer(out);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace pemcal

namespace pemcal {
namespace {

// Joint ML of every block on the same log (configs/accgyro_joint.yaml),
// against the authors' table (PROVENANCE.md, unit #1): the accelerometer as
// above, and the gyroscope scale errors 0.041, 0.457, 0.826 %. Their model
// and procedure differ from ours (and the frame conventions of their
// misalignments are not stated), so only the diagonal scales and the biases
// are compared. The gyroscope scales differ by more than our statistics (the
// authors fit the gyroscope second, with their accelerometer held; see
// real_recordings_mpu9150_test.cc): measured 0.084, 0.001 and 0.081 points,
// so the bound is 0.15 points, 1.8 times the largest.
TEST(AccGyroRealData, JointEstimateAgreesWithThePublishedTable) {
  const std::string dir = testing::MakeTempDir("joint");
  CalibrateRequest request;
  request.config_path = "configs/accgyro_joint.yaml";
  request.output_path = dir + "/result.yaml";
  const CalibrationOutcome out = Calibrate(request, nullptr);
  ASSERT_EQ(out.summary.termination, TerminationType::kConverged);
  EXPECT_TRUE(out.identifiability.identifiable);
  const Eigen::Matrix3d D = accgyro::GainOf(out.theta);
  ExpectAgreesWithTheAuthorsAccelerometer(out);
  const Eigen::Vector3d gyro_scale(0.00041, 0.00457, 0.00826);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(out.theta[accgyro::kGyroGainOffset + 4 * i] - 1.0, gyro_scale[i], 0.0015)
        << "axis " << i;
  }
  // The gauge holds: D's lower triangle stays 0.
  EXPECT_EQ(D(1, 0), 0.0);
  EXPECT_EQ(D(2, 0), 0.0);
  EXPECT_EQ(D(2, 1), 0.0);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace pemcal
