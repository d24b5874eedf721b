// The magnetometer problem's objective and diagnostics when the body's own
// acceleration is carried as filter states (magnetometer_motion_filter.h):
// the plugin's MagProblem keeps its set-up, weights, report and advice, and
// forwards what runs the filter to the problem made here.
#ifndef PEMCAL_MODELS_MAGNETOMETER_MAGNETOMETER_MOTION_H_
#define PEMCAL_MODELS_MAGNETOMETER_MAGNETOMETER_MOTION_H_

#include <memory>
#include <vector>

#include "framework/model_plugin.h"
#include "framework/parameter_layout.h"
#include "models/accgyro/accgyro_motion.h"  // ReportBodyMotion
#include "models/magnetometer/magnetometer_filter.h"

namespace pemcal {
namespace magnetometer {

/// The PredictionErrorProblem of MagMotionFilter over `filter` (shared:
/// later changes of its weights and gate reach it), with the layout of the
/// plugin's problem. Its Report is the stored blocks only; the plugin
/// reports.
std::unique_ptr<CalibrationProblem> MakeMagMotionProblem(std::shared_ptr<const MagFilter> filter,
                                                         const ParameterLayout& layout);

/// The filtered (causal) or RTS-smoothed attitude of the motion filter at
/// theta (the smoother over its 6-dim state, models/imu/motion_smoother.h),
/// one entry per sample; false when the filter cannot be run there.
bool MagMotionAttitude(const MagFilter& filter,
                       const Eigen::VectorXd& theta,
                       AttitudeEstimate estimate,
                       std::vector<AttitudeSample>* out);

}  // namespace magnetometer
}  // namespace pemcal

#endif  // PEMCAL_MODELS_MAGNETOMETER_MAGNETOMETER_MOTION_H_
