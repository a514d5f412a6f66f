# d2delta::server: thin gRPC adapters over d2delta::runtime, and d2deltad.
find_package(yaml-cpp REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)

# The commit in GetRobotInfo; -DD2DELTA_GIT_COMMIT=... where there is no .git
# (the container build).
if(NOT D2DELTA_GIT_COMMIT)
  execute_process(COMMAND git rev-parse --short HEAD
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
    OUTPUT_VARIABLE D2DELTA_GIT_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE
    ERROR_QUIET)
endif()
if(NOT D2DELTA_GIT_COMMIT)
  set(D2DELTA_GIT_COMMIT "unknown")
endif()
configure_file(src/version.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/version.h)

add_library(d2delta_server
  src/access.cc
  src/stream_budget.cc
  src/rpc_metrics.cc
  src/metrics_endpoint.cc
  src/server_metrics.cc
  src/status_mapping.cc
  src/robot_service.cc
  src/kinematics_service.cc
  src/workspace_service.cc
  src/motion_convert.cc
  src/motion_calls.cc
  src/motion_service.cc
  src/state_stream.cc
  src/motion_follow.cc
  src/jog_common.cc
  src/jog_session_calls.cc
  src/request_id.cc
  src/jog_call.cc
  src/debug_service.cc
  src/cell_service.cc
  src/calibration_service.cc
  src/calibration_convert.cc
  src/calibration_job_service.cc
  src/http/connect_protocol.cc
  src/http/connect_bridge.cc
  src/http/elastic_pool.cc
  src/http/tls_context.cc
  src/http/http_endpoint.cc
  src/server.cc)
add_library(d2delta::server ALIAS d2delta_server)
set_target_properties(d2delta_server PROPERTIES EXPORT_NAME server)
target_include_directories(d2delta_server
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  PRIVATE src ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(d2delta_server
  PUBLIC d2delta::runtime d2delta::proto gRPC::grpc++ absl::time
  PRIVATE gRPC::grpc++_reflection OpenSSL::SSL OpenSSL::Crypto
          PkgConfig::HTTPLIB)
d2delta_target_warnings(d2delta_server)

add_executable(d2deltad src/d2deltad_main.cc)
target_include_directories(d2deltad PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
# Where the HMI is when d2deltad runs from the build tree (the install tree's
# share/d2delta/web is tried first).
target_compile_definitions(d2deltad PRIVATE
  D2DELTA_BUILD_WEB_ROOT="${PROJECT_BINARY_DIR}/web")
target_link_libraries(d2deltad PRIVATE d2delta::server CLI11::CLI11)
d2delta_target_warnings(d2deltad)

install(TARGETS d2deltad RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
