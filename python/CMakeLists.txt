# The Python module `polychrome` (pybind11): built into build/python/, so that
#   PYTHONPATH=build/python python3 -c "import polychrome"
# works, and installed by `cmake --install` into <prefix>/${POLYCHROME_PYTHON_INSTALL_DIR}.
execute_process(
  COMMAND ${Python3_EXECUTABLE} -c
    "import sysconfig; print(sysconfig.get_path('platlib', scheme='posix_prefix', vars={'base': '.', 'platbase': '.'}))"
  OUTPUT_VARIABLE POLYCHROME_PYTHON_DEFAULT_DIR OUTPUT_STRIP_TRAILING_WHITESPACE)
string(REGEX REPLACE "^\\./" "" POLYCHROME_PYTHON_DEFAULT_DIR "${POLYCHROME_PYTHON_DEFAULT_DIR}")
set(POLYCHROME_PYTHON_INSTALL_DIR "${POLYCHROME_PYTHON_DEFAULT_DIR}" CACHE STRING
  "Where cmake --install puts the Python module, relative to the prefix")

pybind11_add_module(polychrome_python MODULE polychrome_python.cpp)
set_target_properties(polychrome_python PROPERTIES
  OUTPUT_NAME polychrome LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
# The writers' color rounding (src/io/mesh_writers.h) so that colors equal the CLI's PLY bytes.
target_include_directories(polychrome_python PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(polychrome_python PRIVATE polychrome_core)
install(TARGETS polychrome_python LIBRARY DESTINATION ${POLYCHROME_PYTHON_INSTALL_DIR})

# tests/python (pytest, Debian's python3-pytest) against build/python and build/polychrome.
# Not in a sanitized build: an ASan-instrumented module cannot be loaded into Debian's
# uninstrumented interpreter (the Release build runs tests/python).
if(POLYCHROME_TESTS AND POLYCHROME_SANITIZE)
  message(STATUS "polychrome: sanitized build: tests/python run in the unsanitized build only")
elseif(POLYCHROME_TESTS)
  execute_process(COMMAND ${Python3_EXECUTABLE} -c "import pytest, numpy"
    RESULT_VARIABLE POLYCHROME_PYTEST_MISSING OUTPUT_QUIET ERROR_QUIET)
  if(POLYCHROME_PYTEST_MISSING)
    message(STATUS "polychrome: python3-pytest or python3-numpy missing: tests/python not run")
  else()
    add_test(NAME python COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${PROJECT_SOURCE_DIR}/tests/python)
    set_tests_properties(python PROPERTIES LABELS python ENVIRONMENT
      "PYTHONPATH=${PROJECT_BINARY_DIR}/python;POLYCHROME_BINARY=$<TARGET_FILE:polychrome>")
  endif()
endif()
