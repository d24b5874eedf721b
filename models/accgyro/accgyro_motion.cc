#include "models/accgyro/accgyro_motion.h"

#include <cmath>
#include <utility>

#include "framework/prediction_error_problem.h"
#include "models/accgyro/accgyro_motion_filter.h"
#include "models/imu/attitude_trace.h"

PEMCAL_AUTODIFF_CLASS(pemcal::accgyro::AccGyroMotionCost)

namespace pemcal {
namespace accgyro {

namespace {

class BodyMotionProblem : public PredictionErrorProblem<AccGyroMotionFilter> {
 public:
  BodyMotionProblem(std::shared_ptr<AccGyroMotionFilter> definition, const ParameterLayout& layout)
      : PredictionErrorProblem(std::move(definition), layout) {
    SetSamplePeriod(this->definition().base->log->MedianPeriod());
  }
};

}  // namespace

std::unique_ptr<CalibrationProblem> MakeBodyMotionProblem(
    std::shared_ptr<const AccGyroFilter> filter, const ParameterLayout& layout) {
  auto definition = std::make_shared<AccGyroMotionFilter>();
  definition->base = std::move(filter);
  return std::make_unique<BodyMotionProblem>(std::move(definition), layout);
}

namespace {

// The motion cost over a non-owning view of `filter`: it runs here, once.
AccGyroMotionCost MotionCostOver(const AccGyroFilter& filter) {
  auto definition = std::make_shared<AccGyroMotionFilter>();
  definition->base = std::shared_ptr<const AccGyroFilter>(std::shared_ptr<void>(), &filter);
  return AccGyroMotionCost(std::move(definition));
}

}  // namespace

bool BodyMotionAttitude(const AccGyroFilter& filter,
                        const Eigen::VectorXd& theta,
                        std::vector<AttitudeSample>* out) {
  return imu::FilteredAttitudes(MotionCostOver(filter), theta, filter.log->t, out);
}

bool BodyMotionSmoothedAttitude(const AccGyroFilter& filter,
                                const Eigen::VectorXd& theta,
                                std::vector<AttitudeSample>* out) {
  return imu::SmoothedAttitudes(MotionCostOver(filter), theta, filter.log->t, out);
}

std::vector<NamedValue> ReportBodyMotion(const Eigen::VectorXd& theta) {
  const imu::BodyMotionParameters<double> m = BodyMotionOf(theta.data());
  return {{"motion.acceleration_sd",
           2,
           1,
           Eigen::Vector2d(m.horizontal_sd, m.vertical_sd),
           "m/s^2 (horizontal, vertical)"},
          {"motion.time_constant", 1, 1, Eigen::VectorXd::Constant(1, m.time_constant), "s"}};
}

}  // namespace accgyro
}  // namespace pemcal
