# The IMU layer: what every IMU model plugin shares (the attitude process
# model, the rest likelihood, the first rest's estimates and unit checks,
# applying an affine calibration, exporting it to other tools' formats, its
# report figures, the
# static multi-position fit).
add_library(pemcal_imu imu_rests.cc log_units.cc imu_apply.cc imu_export.cc imu_report.cc rest_norm.cc sphere_fit.cc
  ellipsoid_fit.cc attitude_trace.cc motion_smoother.cc)
add_library(pemcal::imu ALIAS pemcal_imu)
pemcal_target_defaults(pemcal_imu)
target_link_libraries(pemcal_imu PUBLIC pemcal_framework)
