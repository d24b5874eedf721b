# Helpers shared by every folder: one place for warnings and target shapes.

# pemcal_target_defaults(target): warnings and the repository root as the
# include root, so that #include "framework/ekf.h" reads like the tree.
function(pemcal_target_defaults target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
  target_include_directories(${target} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
endfunction()

# pemcal_add_test(name SOURCES ... [LIBS ...]): one GoogleTest executable,
# registered with CTest test by test.
function(pemcal_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  pemcal_target_defaults(${name})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} pemcal_test_utils GTest::gtest GTest::gtest_main)
  gtest_discover_tests(${name} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                       PROPERTIES ENVIRONMENT "PEMCAL_BINARY=$<TARGET_FILE:pemcal>"
                       DISCOVERY_TIMEOUT 60)
endfunction()

# pemcal_add_benchmark(name SOURCES ... [LIBS ...])
function(pemcal_add_benchmark name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  pemcal_target_defaults(${name})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} benchmark::benchmark)
endfunction()
