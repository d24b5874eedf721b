add_library(pemcal_app
  pemcal/calibrate.cc
  pemcal/exit_status.cc
  pemcal/experiment_slurm.cc
  pemcal/compare.cc
  pemcal/compare_backends.cc
  pemcal/experiment_compare.cc
  pemcal/experiment_fleet.cc
  pemcal/experiment_fleet_summary.cc
  pemcal/experiment_logs.cc
  pemcal/experiment.cc
  pemcal/experiment_montecarlo.cc
  pemcal/experiment_report.cc
  pemcal/experiment_summary.cc
  pemcal/experiment_table.cc
  pemcal/simulate.cc
  pemcal/apply.cc
  pemcal/export.cc
  pemcal/report.cc
  pemcal/report_headline.cc
  pemcal/result_nodes.cc
  pemcal/result_summary.cc
  pemcal/data_options.cc
  pemcal/result_yaml.cc
  pemcal/check.cc
  pemcal/check_compare.cc
)
pemcal_target_defaults(pemcal_app)
target_link_libraries(pemcal_app PUBLIC pemcal_models pemcal_optimizers)

add_executable(pemcal pemcal/main.cc pemcal/experiment_cli.cc)
pemcal_target_defaults(pemcal)
target_link_libraries(pemcal PRIVATE pemcal_app CLI11::CLI11)
# The executable is build/pemcal (the documented contract).
set_target_properties(pemcal PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
# Loaded when a configuration chooses them, not linked: built with the program.
add_dependencies(pemcal pemcal_nlopt pemcal_ceres)
