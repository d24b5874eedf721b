// The bundled real log (an MPU-9150, data/mikoff_mpu9150) calibrates, and its
// calibrated norm at rest is closer to g than the raw one.
#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>

#include "apps/pemcal/commands.h"
#include "framework/stationary.h"
#include "models/accgyro/accgyro_filter.h"
#include "tests/test_utils/test_utils.h"

namespace pemcal {
namespace {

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
              rest.segments.size(), raw_dev, cal_dev);
  EXPECT_LT(cal_dev, 0.5 * raw_dev);
  EXPECT_LT(cal_dev, 0.02);  // 0.2 % of g

  // The authors' table for this unit (#1): scale errors 0.363, 0.315, 0.647 %,
  // biases 0.103, 0.097, 0.344 m/s^2 (PROVENANCE.md). Different models and
  // procedures: agreement to 0.3 percentage points and 0.06 m/s^2.
  const Eigen::Vector3d scale_peer(0.00363, 0.00315, 0.00647), bias_peer(0.103, 0.097, 0.344);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(D(i, i) - 1.0, scale_peer[i], 0.003) << "axis " << i;
    EXPECT_NEAR(b[i], bias_peer[i], 0.06) << "axis " << i;
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace pemcal

namespace pemcal {
namespace {

// Joint ML of every block on the same log (configs/accgyro_joint.yaml). The
// authors' table (PROVENANCE.md, unit #1) lists accelerometer scale errors
// 0.363, 0.315, 0.647 %, biases 0.103, 0.097, 0.344 m/s^2, and gyroscope
// scale errors 0.041, 0.457, 0.826 %. Their model and procedure differ from
// ours (and the frame conventions of their misalignments are not stated), so
// only the diagonal scales and the biases are compared: to 0.1 percentage
// points, 0.02 m/s^2 and, for the gyroscope scales, 0.15 points.
TEST(AccGyroRealData, JointEstimateAgreesWithThePublishedTable) {
  const std::string dir = testing::MakeTempDir("joint");
  CalibrateRequest request;
  request.config_path = "configs/accgyro_joint.yaml";
  request.output_path = dir + "/result.yaml";
  const CalibrationOutcome out = Calibrate(request, nullptr);
  ASSERT_EQ(out.summary.termination, TerminationType::kConverged);
  EXPECT_TRUE(out.identifiability.identifiable);
  const Eigen::Matrix3d D = accgyro::GainOf(out.theta);
  const Eigen::Vector3d b = out.theta.segment<3>(accgyro::kAccBiasOffset);
  const Eigen::Vector3d acc_scale(0.00363, 0.00315, 0.00647), acc_bias(0.103, 0.097, 0.344);
  const Eigen::Vector3d gyro_scale(0.00041, 0.00457, 0.00826);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(D(i, i) - 1.0, acc_scale[i], 0.001) << "axis " << i;
    EXPECT_NEAR(b[i], acc_bias[i], 0.02) << "axis " << i;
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
