#include "framework/robust.h"

#include "framework/config.h"

namespace pemcal {

RobustOptions ParseRobustOptions(const ConfigNode& robust) {
  RobustOptions o;
  const std::string loss = robust.GetChoice("loss", "gaussian", {"gaussian", "student_t", "huber"});
  o.loss = loss == "student_t" ? RobustLoss::kStudentT
           : loss == "huber"   ? RobustLoss::kHuber
                               : RobustLoss::kGaussian;
  o.dof = robust.GetDouble("dof", o.dof, 0.5, 1e6);
  o.huber_threshold = robust.GetDouble("huber_threshold", o.huber_threshold, 0.1, 1e3);
  o.max_outer_iterations = robust.GetInt("max_outer_iterations", o.max_outer_iterations, 1, 1000);
  o.weight_tolerance = robust.GetDouble("weight_tolerance", o.weight_tolerance, 0.0, 1.0);
  return o;
}

}  // namespace pemcal
