add_library(pemcal_framework
  atomic_file.cc
  config.cc
  parameter_layout.cc
  sequence.cc
  stationary.cc
  saturation.cc
  identifiability.cc
  sandwich.cc
  local_slope.cc
  statistics.cc
  model_fit.cc
  block_table.cc
  robust.cc
  ekf.cc
  lockstep_gram.cc
  simd.cc
  availability.cc
  svg_plot.cc
  html_report.cc
)
add_library(pemcal::framework ALIAS pemcal_framework)
pemcal_target_defaults(pemcal_framework)
# Ceres' headers only (ceres::Jet, which the scalar traits also accept): its
# libraries are loaded by the Ceres backend alone (optimizers/backend_module.h).
target_link_libraries(pemcal_framework PUBLIC Eigen3::Eigen yaml-cpp Threads::Threads)
target_include_directories(pemcal_framework SYSTEM PUBLIC
                           $<TARGET_PROPERTY:Ceres::ceres,INTERFACE_INCLUDE_DIRECTORIES>)
