# libFuzzer programs (PEMCAL_BUILD_FUZZERS=ON, clang; see README.md,
# "Hardening"). They are built into <build>/fuzz/; the seed corpora are in
# fuzz/corpus/<program>/ and the dictionaries in fuzz/<program>.dict.

# pemcal_add_fuzzer(name SOURCES ... LIBS ...)
function(pemcal_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  pemcal_target_defaults(${name})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
endfunction()

pemcal_add_fuzzer(sequence_fuzzer SOURCES sequence_fuzzer.cc LIBS pemcal_framework)
pemcal_add_fuzzer(config_fuzzer SOURCES config_fuzzer.cc LIBS pemcal_app)
