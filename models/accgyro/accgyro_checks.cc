// The accgyro model's fit checks (CalibrationProblem::FitChecks): the rest
// norms of models/imu/rest_norm.h at theta, over the rests of every part as
// the set-up detected them (setup.rests: the same rests the report's norm
// figures shade).
#include "models/accgyro/accgyro_plugin.h"
#include "models/imu/rest_norm.h"

namespace pemcal {
namespace accgyro {

std::vector<NamedValue> AccGyroFitChecks(const AccGyroSetup& setup,
                                         const AccGyroConfig& config,
                                         const Eigen::VectorXd& theta) {
  const imu::RestNorms norms = imu::ComputeRestNorms(*setup.filter->log,
                                                     GainOf(theta),
                                                     theta.segment<3>(kAccBiasOffset),
                                                     config.gravity,
                                                     setup.rests);
  return imu::RestNormChecks(norms);
}

}  // namespace accgyro
}  // namespace pemcal
