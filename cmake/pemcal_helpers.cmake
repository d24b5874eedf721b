# Helpers shared by every folder: one place for warnings and target shapes.

# pemcal_target_defaults(target): warnings and the repository root as the
# include root, so that #include "framework/ekf.h" reads like the tree.
function(pemcal_target_defaults target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
  target_include_directories(${target} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
endfunction()

# pemcal_dual_lane_sources(files...): the translation units of a directory
# that instantiate the dual-number passes (PEMCAL_AUTODIFF_LANES). GCC turns
# the lane-copy loops of Dual<N> into memcpy and expands it with 16-byte
# moves; the AVX2 twins (framework/simd.h) then read those lanes with 32-byte
# loads, which the CPU cannot forward from two smaller stores: a stall of
# about a dozen cycles each, 2.4 times the time of a 24-lane pass
# (bench/cost_benchmark). Without the pattern the copies stay vector loops.
function(pemcal_dual_lane_sources)
  set_source_files_properties(${ARGN} DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR} PROPERTIES
    COMPILE_OPTIONS "$<$<CXX_COMPILER_ID:GNU>:-fno-tree-loop-distribute-patterns>")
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
