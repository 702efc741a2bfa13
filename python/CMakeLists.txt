# The Python package `tcal` (SPEC 5.5): the extension module tcal._tcal and
# the package's __init__.py, placed in ${PROJECT_BINARY_DIR}/python/tcal so
# that PYTHONPATH=build/<preset>/python imports it from the build tree.
# Debian's /usr/bin/python3 with python3-numpy, pybind11-dev (scripts/setup).
# NO_EXTRAS: no link-time optimisation (the library is not built for it).
pybind11_add_module(tcal_python MODULE NO_EXTRAS tcal_module.cpp)
set_target_properties(tcal_python PROPERTIES OUTPUT_NAME _tcal
                      LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python/tcal)
target_link_libraries(tcal_python PRIVATE tcal fmt::fmt tcal_warnings)
configure_file(tcal/__init__.py ${PROJECT_BINARY_DIR}/python/tcal/__init__.py COPYONLY)

set(TCAL_PYTHON_INSTALL_DIR lib/python3/dist-packages/tcal CACHE STRING
    "where `make install` puts the Python package (relative to the prefix)")
install(TARGETS tcal_python LIBRARY DESTINATION ${TCAL_PYTHON_INSTALL_DIR})
install(FILES tcal/__init__.py DESTINATION ${TCAL_PYTHON_INSTALL_DIR})

if(TCAL_BUILD_TESTS)
  # The pytest suite against the command line on the bundled example.
  add_test(NAME python.pytest
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python.pytest PROPERTIES
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;TCAL_CLI=$<TARGET_FILE:tcal_cli>;TCAL_EXAMPLES=${PROJECT_SOURCE_DIR}/examples"
    SKIP_RETURN_CODE 77)
endif()
# `--target tcal_tests` (the developers' usual build) then also builds the
# module that python.pytest imports.
if(TARGET tcal_tests)
  add_dependencies(tcal_tests tcal_python)
endif()
