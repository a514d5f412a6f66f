# d2delta::runtime: the application layer between the gRPC adapters
# (server/) and the core: motion execution and its hand-overs, calibration
# jobs, the cell data, geometry versions, the stream ticker, the settings and
# the state directory. No gRPC: persisted state and settings use the
# protobuf messages (d2delta::proto_messages). docs/dev/design.md, "Layers".
add_library(d2delta_runtime
  src/log.cc
  src/audit_log.cc
  src/convert.cc
  src/config.cc
  src/motion_config.cc
  src/security_config.cc
  src/http_config.cc
  src/hand_overs.cc
  src/motion_runtime.cc
  src/jog_sessions.cc
  src/request_ids.cc
  src/motion_starts.cc
  src/atomic_file.cc
  src/geometry_versions.cc
  src/cell_store.cc
  src/calibration_jobs.cc)
add_library(d2delta::runtime ALIAS d2delta_runtime)
set_target_properties(d2delta_runtime PROPERTIES EXPORT_NAME runtime)
target_include_directories(d2delta_runtime
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  PRIVATE src)
target_link_libraries(d2delta_runtime
  PUBLIC d2delta::core d2delta::calibration d2delta::proto_messages
         d2delta::config_yaml d2delta::util absl::time
  PRIVATE d2delta::builtin_backends)
d2delta_target_warnings(d2delta_runtime)
