include(${PROJECT_SOURCE_DIR}/cmake/D2deltaTesting.cmake)

add_subdirectory(util)
add_subdirectory(core)
add_subdirectory(runtime)
add_subdirectory(server)
add_subdirectory(client)
# The calibration tests are the heaviest to compile (Ceres): the ASan build
# of the test command leaves them out to stay inside the CI budget
# (docs/dev/testing.md); they run in the normal build.
option(D2DELTA_BUILD_CALIBRATION_TESTS "Build the calibration tests" ON)
if(D2DELTA_BUILD_CALIBRATION_TESTS)
  add_subdirectory(calibration)
endif()
add_subdirectory(modbus)
add_subdirectory(fuzz)
