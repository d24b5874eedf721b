# pemcal: maximum-likelihood calibration of sensor models with an EKF
# prediction-error likelihood. See docs/architecture.md for the architecture.
cmake_minimum_required(VERSION 3.18)
project(pemcal VERSION 0.1.0 LANGUAGES CXX)

option(PEMCAL_BUILD_TESTS "Build the GoogleTest suite" ON)
option(PEMCAL_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(PEMCAL_BUILD_PYTHON "Build the Python module when pybind11 is found" ON)
option(PEMCAL_BROWSER_TEST "Test the HTML report in headless Chromium when it is installed" ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# The backend shared objects (optimizers/backend_module.h) link the project's
# static libraries, so every object is position independent; without
# semantic interposition the code is the same as for a position-independent
# executable (calls inside a library may still be inlined).
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
add_compile_options(-fno-semantic-interposition)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres 2.0 REQUIRED)
find_package(NLopt 2.6 REQUIRED)
find_package(yaml-cpp 0.6 REQUIRED)
find_package(CLI11 2.0 REQUIRED)
find_package(Threads REQUIRED)

include(cmake/pemcal_helpers.cmake)
include(cmake/pemcal_sanitizers.cmake)

add_subdirectory(framework)
add_subdirectory(models)
add_subdirectory(optimizers)
add_subdirectory(apps)

if(PEMCAL_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()

# After the tests: the module registers its pytest suite with ctest.
if(PEMCAL_BUILD_PYTHON)
  add_subdirectory(python)
endif()

if(PEMCAL_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

if(PEMCAL_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()

include(cmake/pemcal_install.cmake)
