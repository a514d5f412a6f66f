# d2delta::calibration: identification of link lengths, joint offsets and the
# measuring device's frame from measured poses (Ceres). Uses d2delta::core
# only: no gRPC, no protobuf. docs/calibration.md.
find_package(Ceres REQUIRED)
find_package(yaml-cpp REQUIRED)

add_library(d2delta_calibration
  src/parameters.cc
  src/options.cc
  src/yaml_util.cc
  src/samples.cc
  src/geometry_io.cc
  src/json_writer.cc
  src/identifiability.cc
  src/calibrate.cc
  src/report_json.cc
  src/report_text.cc
  src/suggest.cc
  src/config.cc
)
add_library(d2delta::calibration ALIAS d2delta_calibration)
set_target_properties(d2delta_calibration PROPERTIES
  EXPORT_NAME calibration OUTPUT_NAME d2delta_calibration)
target_include_directories(d2delta_calibration
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE src)
# Ceres' and Eigen's include directories come from imported targets and are
# therefore SYSTEM: their warnings stay out of -Werror.
target_link_libraries(d2delta_calibration
  PUBLIC d2delta::core absl::status absl::statusor absl::strings
  PRIVATE Ceres::ceres yaml-cpp absl::str_format)
d2delta_target_warnings(d2delta_calibration)

add_executable(d2calib tools/d2calib_main.cc)
target_link_libraries(d2calib PRIVATE d2delta::calibration CLI11::CLI11)
d2delta_target_warnings(d2calib)

# Only the tool is installed: the library is not exported yet (its private
# Ceres and yaml-cpp dependencies are not in d2deltaConfig.cmake).
install(TARGETS d2calib RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
