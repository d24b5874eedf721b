# The Python module `pemcal` (pybind11, numpy arrays in and out): built when
# Debian's pybind11-dev is installed, into build/python/pemcal/ (put
# build/python on PYTHONPATH). Its tests (tests/python, pytest) run from
# ctest when the interpreter has pytest and numpy.
# Debian's interpreter, whose numpy and pytest packages the tests use, even
# when another python3 comes first on PATH.
if(NOT DEFINED PYTHON_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(PYTHON_EXECUTABLE /usr/bin/python3)
endif()
find_package(pybind11 2.6 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(STATUS "pybind11 not found (Debian: pybind11-dev): the Python module is not built")
  return()
endif()

# NO_EXTRAS: no link-time optimisation (a long link for a thin wrapper).
pybind11_add_module(pemcal_python MODULE NO_EXTRAS pemcal_module.cc)
target_link_libraries(pemcal_python PRIVATE pemcal_app)
set_target_properties(pemcal_python PROPERTIES OUTPUT_NAME _pemcal
                      LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python/pemcal)
configure_file(pemcal/__init__.py ${PROJECT_BINARY_DIR}/python/pemcal/__init__.py COPYONLY)
# The NLopt and Ceres backends are looked for beside the program; a Python
# process is not the program, so the module is built after them and finds
# them through the build folder (optimizers/backend_module.h).
add_dependencies(pemcal_python pemcal_nlopt pemcal_ceres)

if(PEMCAL_BUILD_TESTS)
  execute_process(COMMAND ${PYTHON_EXECUTABLE} -c "import pytest, numpy"
                  RESULT_VARIABLE pemcal_python_test_deps OUTPUT_QUIET ERROR_QUIET)
  if(pemcal_python_test_deps EQUAL 0)
    add_test(NAME python_module
             COMMAND ${PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider
                     ${PROJECT_SOURCE_DIR}/tests/python
             WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    set_tests_properties(python_module PROPERTIES
                         ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python")
  else()
    message(STATUS "pytest or numpy missing for ${PYTHON_EXECUTABLE}: tests/python not registered")
  endif()
endif()
