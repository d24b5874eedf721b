pemcal_add_test(cli_test SOURCES cli_test.cc)
add_dependencies(cli_test pemcal)
pemcal_add_test(bad_input_test SOURCES bad_input_test.cc)
add_dependencies(bad_input_test pemcal)
