cmake_minimum_required(VERSION 3.22)
# One version for everything we ship (docs/releasing.md): CMake's package,
# d2deltad --version, the Python wheel and the npm package read VERSION.
file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/VERSION D2DELTA_VERSION LIMIT_COUNT 1)
project(d2delta VERSION ${D2DELTA_VERSION} LANGUAGES CXX)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS VERSION)

# Every executable lands in build/bin, every library in build/lib.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(D2DELTA_BUILD_TESTS "Build the tests" ON)
option(D2DELTA_BUILD_BENCHMARKS "Build the benchmarks" ON)
option(D2DELTA_BUILD_WEB
  "Build the web HMI and type-check the TypeScript client (node and the npm \
packages of package-lock.json; left out with a message without them)" ON)
option(D2DELTA_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(D2DELTA_TSAN
  "ThreadSanitizer build without gRPC (Debian's gRPC and Abseil are not \
built for TSan): the core, the backends and the runtime layer, with \
tests/core and tests/runtime" OFF)

include(GNUInstallDirs)
include(cmake/D2deltaWarnings.cmake)

if(D2DELTA_TSAN)
  find_package(absl CONFIG REQUIRED)
  find_package(CLI11 CONFIG REQUIRED)
  find_package(GTest REQUIRED)
  find_package(Protobuf REQUIRED)
  enable_testing()
  include(cmake/D2deltaTesting.cmake)
  add_subdirectory(util)
  add_subdirectory(core)
  add_subdirectory(proto)  # the messages only
  add_subdirectory(core/backends/sim)
  add_subdirectory(core/backends/modbus)
  add_subdirectory(core/backends/builtin)
  add_subdirectory(calibration)
  add_subdirectory(runtime)
  add_subdirectory(tests/core)
  add_subdirectory(tests/runtime)
  return()
endif()

find_package(absl CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)

add_subdirectory(util)
add_subdirectory(core)
add_subdirectory(proto)
add_subdirectory(core/backends/sim)
add_subdirectory(core/backends/modbus)
add_subdirectory(core/backends/builtin)
add_subdirectory(calibration)
add_subdirectory(runtime)
add_subdirectory(server)
add_subdirectory(client)
if(D2DELTA_BUILD_WEB)
  # Its own binary directory: ${PROJECT_BINARY_DIR}/web is the bundle
  # (d2deltad's default web root), served and installed as it is.
  add_subdirectory(web ${PROJECT_BINARY_DIR}/web-cmake)
endif()

if(D2DELTA_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

if(D2DELTA_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

# Exported package: find_package(d2delta) gives d2delta::core,
# d2delta::calibration and friends (cmake/d2deltaConfig.cmake.in finds their
# dependencies).
include(CMakePackageConfigHelpers)

install(EXPORT d2deltaTargets NAMESPACE d2delta::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/d2delta)
configure_package_config_file(cmake/d2deltaConfig.cmake.in
  ${PROJECT_BINARY_DIR}/d2deltaConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/d2delta)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/d2deltaConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${PROJECT_BINARY_DIR}/d2deltaConfig.cmake
              ${PROJECT_BINARY_DIR}/d2deltaConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/d2delta)
# The licence travels with the package (Apache-2.0, docs/releasing.md);
# d2deltaConfig.cmake names it in d2delta_LICENSE.
install(FILES LICENSE DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/d2delta)
