add_library(pemcal_conformance conformance.cc)
pemcal_target_defaults(pemcal_conformance)
target_link_libraries(pemcal_conformance PUBLIC pemcal_test_utils)

pemcal_add_test(accgyro_conformance_test SOURCES accgyro_conformance_test.cc
                LIBS pemcal_conformance)
pemcal_add_test(magnetometer_conformance_test SOURCES magnetometer_conformance_test.cc
                LIBS pemcal_conformance)
