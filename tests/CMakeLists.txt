add_library(pemcal_test_utils test_utils/test_utils.cc test_utils/magnetometer_study.cc)
pemcal_target_defaults(pemcal_test_utils)
target_link_libraries(pemcal_test_utils PUBLIC pemcal_app GTest::gtest)

add_subdirectory(framework)
add_subdirectory(models)
add_subdirectory(optimizers)
add_subdirectory(apps)
add_subdirectory(experiment)
add_subdirectory(conformance)

# The documentation's links and cited paths (scripts/check_docs.py: README.md
# and docs/*.md; standard library only).
find_package(Python3 COMPONENTS Interpreter QUIET)
if(Python3_Interpreter_FOUND)
  add_test(NAME docs_links
           COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/check_docs.py ${PROJECT_SOURCE_DIR})
else()
  message(STATUS "python3 missing: the documentation link check (docs_links) is not registered")
endif()
