// The IMU layer's figures of the HTML report (framework/report_figure.h):
// what a reviewer of an accelerometer calibration looks at first.
//   - "sphere": raw and calibrated accelerometer samples against the sphere
//     of radius g, projected on the body x-y, x-z and y-z planes (at rest a
//     calibrated sample lies on the sphere; in a turn the hand's
//     acceleration moves it off);
//   - "norm": |y_a| and |D^-1 (y_a - b_a)| over time with the rests shaded
//     and g marked;
//   - "norm-zoom": the same on g +- a few rest-norm RMS (models/imu/rest_norm.h),
//     where the calibration's effect shows, values outside drawn on the edge.
// Units: m/s^2 and s, as in the log.
#ifndef PEMCAL_MODELS_IMU_IMU_REPORT_H_
#define PEMCAL_MODELS_IMU_IMU_REPORT_H_

#include <Eigen/Core>
#include <vector>

#include "framework/report_figure.h"
#include "framework/sequence.h"

namespace pemcal {
namespace imu {

/// `rests`: the rest segments (sample indices) to shade.
std::vector<ReportFigure> AccelerometerFigures(const Sequence& log,
                                               const Eigen::Matrix3d& D,
                                               const Eigen::Vector3d& b_a,
                                               double gravity,
                                               const std::vector<SampleRange>& rests);

}  // namespace imu
}  // namespace pemcal

#endif  // PEMCAL_MODELS_IMU_IMU_REPORT_H_
