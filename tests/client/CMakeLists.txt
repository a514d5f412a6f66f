d2delta_add_realtime_test(client_motion_test client_motion_test.cc d2delta::client
  d2delta::server)
# calibrate capture: the capture functions compiled in, and the d2ctl and
# d2calib binaries run as a user would.
d2delta_add_realtime_test(capture_test capture_test.cc d2delta::client
  d2delta::server d2delta::calibration CLI11::CLI11)
target_sources(capture_test PRIVATE
  ${PROJECT_SOURCE_DIR}/client/cpp/src/d2ctl_capture_run.cc)
target_include_directories(capture_test PRIVATE
  ${PROJECT_SOURCE_DIR}/client/cpp/src)
target_compile_definitions(capture_test PRIVATE
  D2CTL_PATH="$<TARGET_FILE:d2ctl>" D2CALIB_PATH="$<TARGET_FILE:d2calib>")
add_dependencies(capture_test d2ctl d2calib)
