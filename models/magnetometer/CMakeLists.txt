# The magnetometer model plugin: the accgyro model with a magnetometer channel
# in the same filter (magnetometer_filter.h), its start from raw data and
# simulator.
add_library(pemcal_magnetometer magnetometer_plugin.cc magnetometer_simulator.cc
  magnetometer_lanes.cc magnetometer_lanes_wide.cc magnetometer_motion.cc
  magnetometer_motion_lanes.cc magnetometer_motion_lanes_wide.cc)
pemcal_dual_lane_sources(magnetometer_lanes.cc magnetometer_lanes_wide.cc
  magnetometer_motion_lanes.cc magnetometer_motion_lanes_wide.cc)
add_library(pemcal::magnetometer ALIAS pemcal_magnetometer)
pemcal_target_defaults(pemcal_magnetometer)
target_link_libraries(pemcal_magnetometer PUBLIC pemcal_accgyro)
