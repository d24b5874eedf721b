pemcal_add_test(cli_test SOURCES cli_test.cc)
add_dependencies(cli_test pemcal)
pemcal_add_test(bad_input_test SOURCES bad_input_test.cc)
add_dependencies(bad_input_test pemcal)
pemcal_add_test(warm_start_test SOURCES warm_start_test.cc)
pemcal_add_test(report_test SOURCES report_test.cc)

# The HTML report in a real browser (report_browser_test.py): headless
# Chromium and Python's imaging library, both installed by scripts/setup.sh.
if(PEMCAL_BROWSER_TEST)
  find_program(PEMCAL_CHROMIUM NAMES chromium chromium-browser)
  set(pemcal_browser_python /usr/bin/python3)
  execute_process(COMMAND ${pemcal_browser_python} -c "import PIL"
                  RESULT_VARIABLE pemcal_pil OUTPUT_QUIET ERROR_QUIET)
  if(PEMCAL_CHROMIUM AND pemcal_pil EQUAL 0)
    add_test(NAME report_browser
             COMMAND ${pemcal_browser_python} ${CMAKE_CURRENT_SOURCE_DIR}/report_browser_test.py
                     $<TARGET_FILE:pemcal> ${PEMCAL_CHROMIUM}
             WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  else()
    message(STATUS "chromium or python3-pil missing: the report's browser test is not registered")
  endif()
endif()
pemcal_add_test(orientation_test SOURCES orientation_test.cc)
pemcal_add_test(log_format_test SOURCES log_format_test.cc)
pemcal_add_test(logger_mappings_test SOURCES logger_mappings_test.cc)
pemcal_add_test(export_command_test SOURCES export_command_test.cc)
add_dependencies(export_command_test pemcal)
pemcal_add_test(result_summary_test SOURCES result_summary_test.cc)
pemcal_add_test(experiment_slurm_test SOURCES experiment_slurm_test.cc)
add_dependencies(experiment_slurm_test pemcal)
pemcal_add_test(check_simulated_test SOURCES check_simulated_test.cc)
pemcal_add_test(poor_fit_test SOURCES poor_fit_test.cc)
add_dependencies(poor_fit_test pemcal)
pemcal_add_test(check_test SOURCES check_test.cc)
add_dependencies(check_test pemcal)
# The scripts of `pemcal experiment --slurm` on a real one-node Slurm started
# by scripts/slurm_test.sh: as root with Debian's slurm-wlm and munge (.ci/run
# installs them); otherwise it exits with 77, reported as skipped.
add_test(NAME slurm_job_array
         COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/slurm_test.sh $<TARGET_FILE:pemcal>)
set_tests_properties(slurm_job_array PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)
