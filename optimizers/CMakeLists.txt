add_library(pemcal_optimizers
  optimizer.cc
  frozen_weights.cc
  model_selection.cc
  gauss_newton.cc
  nlopt_optimizer.cc
  ceres_optimizer.cc
  register_optimizers.cc
)
add_library(pemcal::optimizers ALIAS pemcal_optimizers)
pemcal_target_defaults(pemcal_optimizers)
target_link_libraries(pemcal_optimizers PUBLIC pemcal_framework PRIVATE NLopt::nlopt Ceres::ceres)
