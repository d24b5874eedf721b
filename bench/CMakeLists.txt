# Google Benchmark programs. They reuse the simulated problems of the test
# utilities and the command-line library, so the numbers measure exactly the
# code paths a calibration runs.
#
#   build/bench/cost_benchmark          EKF cost / gradient / Fisher per sample
#   build/bench/calibration_benchmark   whole `Calibrate` runs, end to end
#
# PEMCAL_SOURCE_DIR lets the programs find the bundled configs and logs
# whatever the working directory is.

pemcal_add_benchmark(cost_benchmark
  SOURCES cost_benchmark.cc alloc_counter.cc
  LIBS pemcal_test_utils pemcal_app)

pemcal_add_benchmark(calibration_benchmark
  SOURCES calibration_benchmark.cc
  LIBS pemcal_test_utils pemcal_app yaml-cpp)

foreach(target cost_benchmark calibration_benchmark)
  target_compile_definitions(${target} PRIVATE PEMCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()

#   build/bench/backend_benchmark       whole minimisations per optimizer backend
pemcal_add_benchmark(backend_benchmark
  SOURCES backend_benchmark.cc
  LIBS pemcal_test_utils pemcal_app)

#   build/bench/magnetometer_benchmark  the magnetometer model: --study RUNS huang|handheld
#                                       (Monte Carlo against the Fisher bound) and a
#                                       batch of 30 simulated sensors
pemcal_add_benchmark(magnetometer_benchmark
  SOURCES magnetometer_benchmark.cc
  LIBS pemcal_test_utils pemcal_app)
