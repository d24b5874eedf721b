// The accgyro problem's objective and diagnostics when the body's own
// acceleration is carried as filter states (accgyro_motion_filter.h): the
// plugin's AccGyroProblem keeps its set-up, report and advice, and forwards
// what runs the filter to the problem made here.
#ifndef PEMCAL_MODELS_ACCGYRO_ACCGYRO_MOTION_H_
#define PEMCAL_MODELS_ACCGYRO_ACCGYRO_MOTION_H_

#include <memory>
#include <vector>

#include "framework/model_plugin.h"
#include "framework/parameter_layout.h"
#include "models/accgyro/accgyro_filter.h"

namespace pemcal {
namespace accgyro {

/// Start values of the motion blocks: s_h = s_v = 0.5 m/s^2 (a hand's
/// acceleration on the bundled logs is 0.1-2 m/s^2) and tau = 0.3 s (a hand
/// reverses within a few tenths of a second). The fit depends on the start:
/// over the 100 simulated logs of tests/models/accgyro_motion_test.cc (tau
/// 0.3 s) the pooled NEES of D and b_a is 1.08 from 0.3 s, 1.14 from 0.1 s
/// and 1.30 from 0.03 s (the fits end at stationary points up to 0.4 apart
/// in V), and on the MPU-9150 log imu1 (tau 5 ms) the first step from 0.3 s
/// overshoots to tau = 0.1 ms, where V is flat in tau, and stalls (from
/// 0.03 s all five MPU-9150 logs converge).
inline constexpr double kBodyMotionSdStart = 0.5;
inline constexpr double kBodyMotionTimeStart = 0.3;

/// The PredictionErrorProblem of AccGyroMotionFilter over `filter` (shared:
/// later changes of its weights reach it), with the layout of the plugin's
/// problem. Its Report is the stored blocks only; the plugin reports.
std::unique_ptr<CalibrationProblem> MakeBodyMotionProblem(
    std::shared_ptr<const AccGyroFilter> filter, const ParameterLayout& layout);

/// The filtered (causal) attitude of the motion filter at theta, one entry
/// per sample; false when the filter cannot be run there.
bool BodyMotionAttitude(const AccGyroFilter& filter,
                        const Eigen::VectorXd& theta,
                        std::vector<AttitudeSample>* out);

/// The RTS-smoothed attitude of the motion filter at theta, over its 6-dim
/// state (models/imu/motion_smoother.h); false when the filter cannot be
/// run there.
bool BodyMotionSmoothedAttitude(const AccGyroFilter& filter,
                                const Eigen::VectorXd& theta,
                                std::vector<AttitudeSample>* out);

/// The result's motion quantities at theta: motion.acceleration_sd (s_h,
/// s_v, m/s^2) and motion.time_constant (tau, s).
std::vector<NamedValue> ReportBodyMotion(const Eigen::VectorXd& theta);

}  // namespace accgyro
}  // namespace pemcal

#endif  // PEMCAL_MODELS_ACCGYRO_ACCGYRO_MOTION_H_
