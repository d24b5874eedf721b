#include "models/magnetometer/magnetometer_motion.h"

#include <utility>

#include "framework/prediction_error_problem.h"
#include "models/imu/attitude_trace.h"
#include "models/magnetometer/magnetometer_motion_filter.h"

PEMCAL_AUTODIFF_CLASS(pemcal::magnetometer::MagMotionCost)

namespace pemcal {
namespace magnetometer {

namespace {

class MagMotionProblem : public PredictionErrorProblem<MagMotionFilter> {
 public:
  MagMotionProblem(std::shared_ptr<MagMotionFilter> definition, const ParameterLayout& layout)
      : PredictionErrorProblem(std::move(definition), layout) {
    SetSamplePeriod(this->definition().base->log().MedianPeriod());
  }
  std::string ChannelName(int j) const override {
    return j == 0 ? "accelerometer" : "magnetometer";
  }
};

}  // namespace

std::unique_ptr<CalibrationProblem> MakeMagMotionProblem(std::shared_ptr<const MagFilter> filter,
                                                         const ParameterLayout& layout) {
  auto definition = std::make_shared<MagMotionFilter>(std::move(filter));
  return std::make_unique<MagMotionProblem>(std::move(definition), layout);
}

bool MagMotionAttitude(const MagFilter& filter,
                       const Eigen::VectorXd& theta,
                       AttitudeEstimate estimate,
                       std::vector<AttitudeSample>* out) {
  // A non-owning view: the cost runs once, here.
  auto definition = std::make_shared<MagMotionFilter>(
      std::shared_ptr<const MagFilter>(std::shared_ptr<void>(), &filter));
  const MagMotionCost cost(definition);
  return imu::AttitudeTrace(cost, theta, estimate, filter.log().t, out);
}

}  // namespace magnetometer
}  // namespace pemcal
