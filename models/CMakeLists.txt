add_subdirectory(imu)
add_subdirectory(accgyro)
add_subdirectory(magnetometer)

add_library(pemcal_models register_models.cc)
add_library(pemcal::models ALIAS pemcal_models)
pemcal_target_defaults(pemcal_models)
target_link_libraries(pemcal_models PUBLIC pemcal_accgyro pemcal_magnetometer)
