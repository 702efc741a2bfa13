find_package(GTest REQUIRED)
include(GoogleTest)
find_program(CARTCONVERT CartConvert REQUIRED)

file(GLOB TCAL_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(tcal_tests ${TCAL_TEST_SOURCES})
target_link_libraries(tcal_tests PRIVATE tcal GTest::gtest GTest::gtest_main fmt::fmt
                      GeographicLib::GeographicLib Ceres::ceres tcal_warnings)
target_compile_definitions(tcal_tests PRIVATE
  TCAL_CARTCONVERT="${CARTCONVERT}"
  TCAL_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
  TCAL_ASTROPY_REFERENCE="${CMAKE_CURRENT_SOURCE_DIR}/astropy_reference.py"
  TCAL_EXAMPLES="${PROJECT_SOURCE_DIR}/examples"
  TCAL_SHARED_EXTERNAL="${PROJECT_SOURCE_DIR}/../shared/external"
  TCAL_CLI="$<TARGET_FILE:tcal_cli>")
# test_drive_log runs `tcal sightings` end to end.
add_dependencies(tcal_tests tcal_cli)
gtest_discover_tests(tcal_tests DISCOVERY_TIMEOUT 60)

# Command-line tests: each case of cli/cli_tests.sh is one CTest test.
file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_tests.sh TCAL_CLI_LINES REGEX "^case_[a-z0-9_]+\\(\\)")
foreach(line ${TCAL_CLI_LINES})
  string(REGEX REPLACE "^case_([a-z0-9_]+)\\(\\).*" "\\1" case ${line})
  add_test(NAME cli.${case}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_tests.sh ${case} $<TARGET_FILE:tcal_cli>
                   ${CMAKE_CURRENT_SOURCE_DIR} ${CARTCONVERT})
  # A case that cannot run here (no mount namespace) exits 77: skipped.
  set_tests_properties(cli.${case} PROPERTIES SKIP_RETURN_CODE 77)
endforeach()

# The installed package works for a consumer project via find_package(tcal).
add_test(NAME consumer.find_package
         COMMAND ${CMAKE_COMMAND} -DTCAL_BUILD_DIR=${PROJECT_BINARY_DIR}
                 -DCONSUMER_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
                 -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer-work
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer_test.cmake)

# The bad-input corpus: each line of bad_inputs/MANIFEST is one test.
file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/bad_inputs/MANIFEST TCAL_BAD_LINES REGEX "^[a-z0-9_]+\t")
foreach(line ${TCAL_BAD_LINES})
  string(REGEX REPLACE "\t.*" "" case ${line})
  add_test(NAME bad_input.${case}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bad_inputs/run_case.sh ${case}
                   $<TARGET_FILE:tcal_cli> ${CMAKE_CURRENT_SOURCE_DIR}/bad_inputs)
endforeach()
