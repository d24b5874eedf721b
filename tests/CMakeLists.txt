add_library(pemcal_test_utils test_utils/test_utils.cc)
pemcal_target_defaults(pemcal_test_utils)
target_link_libraries(pemcal_test_utils PUBLIC pemcal_app GTest::gtest)

add_subdirectory(framework)
add_subdirectory(models)
add_subdirectory(optimizers)
add_subdirectory(apps)
add_subdirectory(conformance)
