# libFuzzer programs (PEMCAL_BUILD_FUZZERS=ON, clang; see docs/development.md,
# "Hardening"). They are built into <build>/fuzz/; the seed corpora are in
# fuzz/corpus/<program>/ and the dictionaries in fuzz/<program>.dict.
#
# Coverage feedback: each program compiles its own copy of the readers it
# fuzzes (COVERED) with -fsanitize=fuzzer-no-link. An object file on the
# link line defines those symbols, so the same members of the (sanitized,
# uninstrumented) libraries are never pulled in: one definition each. The
# rest of the library code runs sanitized but gives no coverage, which keeps
# the libraries shared with the sanitized tests (built once, tests at full
# speed: coverage instrumentation in every library made the sanitized suite
# three times as long).

# pemcal_add_fuzzer(name SOURCES ... COVERED ... LIBS ...)
function(pemcal_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "SOURCES;COVERED;LIBS" ${ARGN})
  list(TRANSFORM ARG_COVERED PREPEND ${PROJECT_SOURCE_DIR}/)
  add_executable(${name} ${ARG_SOURCES} ${ARG_COVERED})
  pemcal_target_defaults(${name})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer-no-link)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
endfunction()

pemcal_add_fuzzer(sequence_fuzzer SOURCES sequence_fuzzer.cc
                  COVERED framework/sequence.cc
                  LIBS pemcal_framework)
pemcal_add_fuzzer(config_fuzzer SOURCES config_fuzzer.cc
                  COVERED framework/config.cc apps/pemcal/data_options.cc apps/pemcal/result_yaml.cc
                  LIBS pemcal_app)
