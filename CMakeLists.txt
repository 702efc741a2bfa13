cmake_minimum_required(VERSION 3.25)
project(tcal VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Calibration and pointing of the tracking turntable of a vehicle-borne EO system")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")

option(TCAL_WERROR "Treat warnings as errors" OFF)
option(TCAL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(TCAL_BUILD_TESTS "Build the tests" ON)
option(TCAL_BUILD_BENCH "Build the benchmarks" ON)
option(TCAL_FUZZ "Build the libFuzzer targets (clang)" OFF)
option(TCAL_PYTHON "Build the Python package (pybind11; python/)" ON)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(GeographicLib REQUIRED)
find_package(ERFA REQUIRED)
find_package(Ceres REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
# Debian's libraries for what tcal once wrote by hand (issue 28): SHA-256
# from libcrypto, NovAtel's CRC-32 from zlib.
find_package(OpenSSL 1.1 REQUIRED COMPONENTS Crypto)
find_package(ZLIB REQUIRED)

add_library(tcal_warnings INTERFACE)
target_compile_options(tcal_warnings INTERFACE -Wall -Wextra -Wpedantic
                       $<$<BOOL:${TCAL_WERROR}>:-Werror>)
if(TCAL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

if(TCAL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "TCAL_FUZZ needs clang (use the fuzz preset)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

configure_file(cmake/version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/tcal/version.hpp @ONLY)

file(GLOB TCAL_SOURCES CONFIGURE_DEPENDS src/*.cpp)
add_library(tcal ${TCAL_SOURCES})
add_library(tcal::tcal ALIAS tcal)
target_include_directories(tcal PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(tcal
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE GeographicLib::GeographicLib ERFA::erfa Ceres::ceres fmt::fmt Threads::Threads
          OpenSSL::Crypto ZLIB::ZLIB $<BUILD_INTERFACE:tcal_warnings>)
set_target_properties(tcal PROPERTIES POSITION_INDEPENDENT_CODE ON)

file(GLOB TCAL_APP_SOURCES CONFIGURE_DEPENDS apps/*.cpp)
add_executable(tcal_cli ${TCAL_APP_SOURCES})
set_target_properties(tcal_cli PROPERTIES OUTPUT_NAME tcal)
target_link_libraries(tcal_cli PRIVATE tcal CLI11::CLI11 fmt::fmt GeographicLib::GeographicLib
                      Threads::Threads tcal_warnings)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(TARGETS tcal EXPORT tcalTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS tcal_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/tcal DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/generated/tcal/version.hpp
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/tcal)
set(TCAL_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/tcal)
install(EXPORT tcalTargets NAMESPACE tcal:: DESTINATION ${TCAL_CMAKE_DIR})
configure_package_config_file(cmake/tcalConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/tcalConfig.cmake
                              INSTALL_DESTINATION ${TCAL_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/tcalConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/tcalConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/tcalConfigVersion.cmake
              cmake/FindGeographicLib.cmake
              cmake/FindERFA.cmake
        DESTINATION ${TCAL_CMAKE_DIR})

if(TCAL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(TCAL_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(TCAL_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(TCAL_PYTHON)
  # Debian's interpreter, whose numpy and pytest scripts/setup installs (not
  # whatever python3 comes first on PATH).
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(pybind11 2.6 CONFIG REQUIRED)
  add_subdirectory(python)
endif()
