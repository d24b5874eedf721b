# Sanitized builds and the libFuzzer targets (docs/development.md, "Hardening").
#
#   PEMCAL_SANITIZE=ON       every project target is compiled and linked with
#                            AddressSanitizer and UndefinedBehaviorSanitizer
#                            (gcc or clang); any report ends the process.
#   PEMCAL_BUILD_FUZZERS=ON  the same sanitizers and the fuzz/ programs
#                            (clang only), in the same tree as the tests:
#                            libFuzzer's coverage feedback is compiled into
#                            each program's own copy of the readers it
#                            fuzzes (fuzz/CMakeLists.txt), not into the
#                            libraries, so the sanitized tests do not pay
#                            for it and the libraries are built once.
#
# Use a build folder of its own: the flags apply to every target.
# The optimisation level is the build type's (e.g. RelWithDebInfo with
# -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1", as .ci/run does).

option(PEMCAL_SANITIZE "Build every target with AddressSanitizer and UBSan" OFF)
option(PEMCAL_BUILD_FUZZERS "Build the libFuzzer programs in fuzz/ (clang; implies the sanitizers)"
       OFF)

if(PEMCAL_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR
      "PEMCAL_BUILD_FUZZERS=ON needs clang (libFuzzer), but the C++ compiler is "
      "${CMAKE_CXX_COMPILER_ID} (${CMAKE_CXX_COMPILER}). Configure a new build folder with "
      "-DCMAKE_CXX_COMPILER=clang++.")
  endif()
  include(CheckCXXSourceCompiles)
  set(CMAKE_REQUIRED_FLAGS "-fsanitize=fuzzer,address,undefined")
  set(CMAKE_REQUIRED_LINK_OPTIONS "-fsanitize=fuzzer,address,undefined")
  check_cxx_source_compiles([[
    #include <cstddef>
    #include <cstdint>
    extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t*, std::size_t) { return 0; }
  ]] PEMCAL_HAVE_LIBFUZZER)
  unset(CMAKE_REQUIRED_FLAGS)
  unset(CMAKE_REQUIRED_LINK_OPTIONS)
  if(NOT PEMCAL_HAVE_LIBFUZZER)
    message(FATAL_ERROR
      "PEMCAL_BUILD_FUZZERS=ON: ${CMAKE_CXX_COMPILER} cannot link a program with "
      "-fsanitize=fuzzer,address,undefined; install the libFuzzer and sanitizer runtimes "
      "(Debian 12: libclang-rt-14-dev).")
  endif()
endif()

if(PEMCAL_SANITIZE OR PEMCAL_BUILD_FUZZERS)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
