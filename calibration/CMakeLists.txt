# d2delta::calibration: identification of link lengths, joint offsets and the
# measuring device's frame from measured poses (Ceres). Uses d2delta::core
# and, for its result's schema (d2delta.v1.CalibrationResult), the protobuf
# messages of d2delta::proto_messages: no gRPC (d2calib links none; the
# test calib_d2calib_links_no_grpc checks). docs/calibration.md.
find_package(Ceres REQUIRED)
find_package(yaml-cpp REQUIRED)
# The JSON samples reader (strict JSON with each value's offset, for line
# numbers): Debian's libjsoncpp-dev, target JsonCpp::JsonCpp.
find_package(jsoncpp CONFIG REQUIRED)

# d2delta::calibration_result: the result file's one writer and reader
# (result_json.h), on the messages alone: what d2ctl links to read a result
# file, without Ceres and the fit.
add_library(d2delta_calibration_result src/result_json.cc)
add_library(d2delta::calibration_result ALIAS d2delta_calibration_result)
set_target_properties(d2delta_calibration_result PROPERTIES
  EXPORT_NAME calibration_result OUTPUT_NAME d2delta_calibration_result)
target_include_directories(d2delta_calibration_result
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(d2delta_calibration_result
  PUBLIC d2delta::proto_messages absl::status absl::statusor absl::strings)
d2delta_target_warnings(d2delta_calibration_result)

add_library(d2delta_calibration
  src/parameters.cc
  src/options.cc
  src/yaml_util.cc
  src/sample_check.cc
  src/samples.cc
  src/samples_json.cc
  src/geometry_io.cc
  src/identifiability.cc
  src/progress.cc
  src/residuals.cc
  src/calibrate.cc
  src/result_proto.cc
  src/report_text.cc
  src/suggest.cc
  src/config.cc
  src/merge_csv.cc
  src/merge.cc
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
  PUBLIC d2delta::core d2delta::calibration_result d2delta::proto_messages
         absl::status absl::statusor absl::strings
  PRIVATE Ceres::ceres yaml-cpp JsonCpp::JsonCpp absl::str_format)
d2delta_target_warnings(d2delta_calibration)

add_executable(d2calib tools/d2calib_main.cc)
target_link_libraries(d2calib PRIVATE d2delta::calibration CLI11::CLI11)
d2delta_target_warnings(d2calib)

# Exported as d2delta::calibration (find_package(d2delta)). The library is
# static, so its private Ceres, yaml-cpp and jsoncpp stay link dependencies of its
# users: d2deltaConfig.cmake finds them. Only the public headers
# (include/d2delta/calibration) are installed, not src/.
install(TARGETS d2delta_calibration_result d2delta_calibration d2calib EXPORT d2deltaTargets
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
