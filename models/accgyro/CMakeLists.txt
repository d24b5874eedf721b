add_library(pemcal_accgyro accgyro_plugin.cc accgyro_simulator.cc)
add_library(pemcal::accgyro ALIAS pemcal_accgyro)
pemcal_target_defaults(pemcal_accgyro)
target_link_libraries(pemcal_accgyro PUBLIC pemcal_framework)
