# d2delta::client: typed C++ client of d2deltad, and the d2ctl CLI.
add_library(d2delta_client src/client.cc src/record_csv.cc src/workspace_svg.cc)
add_library(d2delta::client ALIAS d2delta_client)
set_target_properties(d2delta_client PROPERTIES EXPORT_NAME client)
target_include_directories(d2delta_client
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(d2delta_client PUBLIC d2delta::proto d2delta::util
  gRPC::grpc++ absl::status absl::statusor absl::time absl::str_format
  absl::strings)
d2delta_target_warnings(d2delta_client)
install(TARGETS d2delta_client EXPORT d2deltaTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

add_executable(d2ctl src/d2ctl_main.cc src/d2ctl_common.cc src/d2ctl_motion.cc
  src/d2ctl_calibration.cc src/d2ctl_calibration_job.cc src/d2ctl_capture.cc
  src/d2ctl_capture_run.cc src/d2ctl_cell.cc src/d2ctl_jog.cc src/d2ctl_token.cc)
# Neither the core nor the calibration library: what d2ctl shares with them
# (CSV tables, error payloads, file reads, digests) is in d2delta::util, the
# result file's reader (calibrate apply) in d2delta::calibration_result
# (protobuf only). OpenSSL: the random bytes of `d2ctl token new`.
find_package(OpenSSL REQUIRED)
target_link_libraries(d2ctl PRIVATE d2delta::client
  d2delta::calibration_result CLI11::CLI11 OpenSSL::Crypto)
target_compile_definitions(d2ctl PRIVATE D2DELTA_VERSION="${PROJECT_VERSION}")
d2delta_target_warnings(d2ctl)
install(TARGETS d2ctl RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
