add_library(pemcal_accgyro accgyro_plugin.cc accgyro_checks.cc accgyro_simulator.cc
  accgyro_lanes_6_12.cc accgyro_lanes_16.cc
  accgyro_lanes_24.cc accgyro_lanes_36.cc accgyro_motion.cc accgyro_motion_lanes_narrow.cc
  accgyro_motion_lanes_wide.cc)
add_library(pemcal::accgyro ALIAS pemcal_accgyro)
pemcal_target_defaults(pemcal_accgyro)
target_link_libraries(pemcal_accgyro PUBLIC pemcal_imu)
pemcal_dual_lane_sources(accgyro_lanes_6_12.cc accgyro_lanes_16.cc accgyro_lanes_24.cc
  accgyro_lanes_36.cc accgyro_motion_lanes_narrow.cc accgyro_motion_lanes_wide.cc)
