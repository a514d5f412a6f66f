# d2delta::proto_messages: C++ messages of proto/d2delta/**, plus the
# google.rpc status/details messages (from Debian's
# golang-github-gogo-googleapis-dev, plain proto3 files).
# d2delta::proto: the gRPC service stubs on top. Python stubs go to
# build/python. Generated code gets no warning flags and is a SYSTEM include.



set(D2DELTA_GOOGLEAPIS_DIR "/usr/share/gocode/src/github.com/gogo/googleapis"
    CACHE PATH "Directory holding google/rpc/status.proto and error_details.proto")
if(NOT EXISTS "${D2DELTA_GOOGLEAPIS_DIR}/google/rpc/status.proto")
  message(FATAL_ERROR "google/rpc/status.proto not found under "
    "${D2DELTA_GOOGLEAPIS_DIR}: run scripts/install-deps.sh "
    "(package golang-github-gogo-googleapis-dev)")
endif()

set(D2DELTA_PROTOS
  ${CMAKE_CURRENT_SOURCE_DIR}/d2delta/v1/access.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/d2delta/v1/error_reason.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/d2delta/v1/types.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/d2delta/v1/robot_service.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/d2delta/v1/kinematics_service.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/d2delta/v1/workspace_service.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/d2delta/v1/motion_service.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/d2delta/v1/debug_service.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/d2delta/v1/calibration_service.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/d2delta/v1/cell_service.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/d2delta/config/v1/server_config.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/d2delta/config/v1/sim_config.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/d2delta/config/v1/modbus_config.proto)
set(D2DELTA_SERVICE_PROTOS
  ${CMAKE_CURRENT_SOURCE_DIR}/d2delta/v1/robot_service.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/d2delta/v1/kinematics_service.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/d2delta/v1/workspace_service.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/d2delta/v1/motion_service.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/d2delta/v1/debug_service.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/d2delta/v1/calibration_service.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/d2delta/v1/cell_service.proto)
set(GOOGLE_RPC_PROTOS
  ${D2DELTA_GOOGLEAPIS_DIR}/google/rpc/status.proto
  ${D2DELTA_GOOGLEAPIS_DIR}/google/rpc/error_details.proto)
set(D2DELTA_PROTO_IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR} ${D2DELTA_GOOGLEAPIS_DIR})

# google/rpc and grpc/health lie outside the source tree, where
# protobuf_generate() picks wrong output paths: generate them with plain
# commands (health also gets its gRPC client stub for d2ctl).
set(GRPC_PROTO_DIR "/usr/share/grpc-proto" CACHE PATH
    "Directory holding grpc/health/v1/health.proto (Debian grpc-proto)")
set(_external_sources)
foreach(name status error_details)
  list(APPEND _external_sources
    ${CMAKE_CURRENT_BINARY_DIR}/google/rpc/${name}.pb.cc
    ${CMAKE_CURRENT_BINARY_DIR}/google/rpc/${name}.pb.h)
endforeach()
add_custom_command(
  OUTPUT ${_external_sources}
  COMMAND protobuf::protoc -I${D2DELTA_GOOGLEAPIS_DIR}
          --cpp_out=${CMAKE_CURRENT_BINARY_DIR} ${GOOGLE_RPC_PROTOS}
  DEPENDS ${GOOGLE_RPC_PROTOS}
  COMMENT "Generating C++ for google/rpc/{status,error_details}.proto")
# Health (d2ctl health). Not reflection: libgrpc++_reflection already
# defines its messages, and a second copy would clash at start-up.
# Not in the ThreadSanitizer build (messages only: no gRPC there).
if(NOT D2DELTA_TSAN)
foreach(stem health/v1/health)
  set(_proto ${GRPC_PROTO_DIR}/grpc/${stem}.proto)
  set(_out ${CMAKE_CURRENT_BINARY_DIR}/grpc/${stem})
  add_custom_command(
    OUTPUT ${_out}.pb.cc ${_out}.pb.h ${_out}.grpc.pb.cc ${_out}.grpc.pb.h
    COMMAND protobuf::protoc -I${GRPC_PROTO_DIR}
            --cpp_out=${CMAKE_CURRENT_BINARY_DIR}
            --grpc_out=${CMAKE_CURRENT_BINARY_DIR}
            --plugin=protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>
            ${_proto}
    DEPENDS ${_proto}
    COMMENT "Generating C++ for grpc/${stem}.proto")
  list(APPEND _external_sources
    ${_out}.pb.cc ${_out}.pb.h ${_out}.grpc.pb.cc ${_out}.grpc.pb.h)
endforeach()
endif()

# Two libraries: the messages alone (d2delta::proto_messages: protobuf, no
# gRPC; what the runtime and calibration persist and exchange) and the gRPC
# service stubs on top of them (d2delta::proto: the server and the clients).
set(_health_sources ${_external_sources})
list(FILTER _health_sources INCLUDE REGEX "/grpc/health/")
set(_rpc_sources ${_external_sources})
list(FILTER _rpc_sources EXCLUDE REGEX "/grpc/health/")

# Installed headers: ours under include/ (d2delta/v1/*.pb.h next to the
# libraries' headers), the third-party messages each under their own
# directory, so that a consumer with its own google/rpc (googleapis) never
# finds ours first (docs/getting-started-cpp.md, "Your own google.rpc").
set(D2DELTA_GOOGLEAPIS_INCLUDEDIR
    ${CMAKE_INSTALL_INCLUDEDIR}/d2delta/third_party/googleapis)
set(D2DELTA_GRPC_HEALTH_INCLUDEDIR
    ${CMAKE_INSTALL_INCLUDEDIR}/d2delta/third_party/grpc-health)

# google.rpc's Status and ErrorInfo, in a library of their own:
# d2delta::google_rpc_copy is our copy, d2delta::google_rpc what our
# messages link. The installed package config lets a consumer point the
# latter at its own google.rpc library (D2DELTA_GOOGLE_RPC_TARGET): two
# copies of google/rpc/status.proto in one process abort at start-up
# ("File already exists in database").
add_library(d2delta_google_rpc_copy ${_rpc_sources})
add_library(d2delta::google_rpc_copy ALIAS d2delta_google_rpc_copy)
set_target_properties(d2delta_google_rpc_copy PROPERTIES
  UNITY_BUILD OFF EXPORT_NAME google_rpc_copy)
target_link_libraries(d2delta_google_rpc_copy PUBLIC protobuf::libprotobuf)
target_include_directories(d2delta_google_rpc_copy SYSTEM PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}>
  $<INSTALL_INTERFACE:${D2DELTA_GOOGLEAPIS_INCLUDEDIR}>)
add_library(d2delta_google_rpc INTERFACE)
add_library(d2delta::google_rpc ALIAS d2delta_google_rpc)
set_target_properties(d2delta_google_rpc PROPERTIES EXPORT_NAME google_rpc)
target_link_libraries(d2delta_google_rpc INTERFACE d2delta::google_rpc_copy)

add_library(d2delta_proto_messages ${D2DELTA_PROTOS})
add_library(d2delta::proto_messages ALIAS d2delta_proto_messages)
# Generated files each define the same file-level statics (schemas,
# file_default_instances): never merged into one unity source.
set_target_properties(d2delta_proto_messages PROPERTIES
  UNITY_BUILD OFF EXPORT_NAME proto_messages)
target_link_libraries(d2delta_proto_messages
  PUBLIC protobuf::libprotobuf d2delta::google_rpc)
target_include_directories(d2delta_proto_messages SYSTEM PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
protobuf_generate(TARGET d2delta_proto_messages LANGUAGE cpp
  IMPORT_DIRS ${D2DELTA_PROTO_IMPORT_DIRS}
  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})

if(NOT D2DELTA_TSAN)
add_library(d2delta_proto ${_health_sources})
add_library(d2delta::proto ALIAS d2delta_proto)
set_target_properties(d2delta_proto PROPERTIES
  UNITY_BUILD OFF EXPORT_NAME proto)
target_link_libraries(d2delta_proto PUBLIC d2delta::proto_messages gRPC::grpc++)
target_include_directories(d2delta_proto SYSTEM PUBLIC
  $<INSTALL_INTERFACE:${D2DELTA_GRPC_HEALTH_INCLUDEDIR}>)
protobuf_generate(TARGET d2delta_proto LANGUAGE grpc
  PROTOS ${D2DELTA_SERVICE_PROTOS}
  GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
  PLUGIN "protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>"
  IMPORT_DIRS ${D2DELTA_PROTO_IMPORT_DIRS}
  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})

# Python: messages and stubs into build/python (next to the hand-written
# package, copied there by client/python), each with its typed stub (.pyi)
# from Debian's mypy-protobuf: protoc 3.21's own --pyi_out does not pass
# mypy. google/rpc goes into the package privately, as d2delta/_google_rpc
# (python_private_rpc.cmake says why).
set(D2DELTA_PYTHON_DIR ${PROJECT_BINARY_DIR}/python CACHE INTERNAL "")
find_program(GRPC_PYTHON_PLUGIN grpc_python_plugin REQUIRED)
# Optional only for builds that ship no wheel (the container image's build
# stage has no mypy-protobuf); scripts/test.sh's type check and
# tests/python/test_version.py fail on a wheel without the .pyi.
find_program(PROTOC_GEN_MYPY protoc-gen-mypy)
find_program(PROTOC_GEN_MYPY_GRPC protoc-gen-mypy_grpc)
set(_py_typed OFF)
set(_py_types_args)
if(PROTOC_GEN_MYPY AND PROTOC_GEN_MYPY_GRPC)
  set(_py_typed ON)
  set(_py_types_args --mypy_out=${D2DELTA_PYTHON_DIR}
      --mypy_grpc_out=${D2DELTA_PYTHON_DIR}
      --plugin=protoc-gen-mypy=${PROTOC_GEN_MYPY}
      --plugin=protoc-gen-mypy_grpc=${PROTOC_GEN_MYPY_GRPC})
else()
  message(STATUS "protoc-gen-mypy not found (scripts/install-deps.sh: "
    "mypy-protobuf): the Python stubs get no .pyi")
endif()
set(_py_exts py)
if(_py_typed)
  list(APPEND _py_exts pyi)
endif()
set(_py_outputs)
foreach(proto ${D2DELTA_PROTOS})
  file(RELATIVE_PATH rel ${CMAKE_CURRENT_SOURCE_DIR} ${proto})
  string(REGEX REPLACE "\\.proto$" "" stem ${rel})
  foreach(ext ${_py_exts})
    list(APPEND _py_outputs ${D2DELTA_PYTHON_DIR}/${stem}_pb2.${ext})
    if(proto IN_LIST D2DELTA_SERVICE_PROTOS)
      list(APPEND _py_outputs ${D2DELTA_PYTHON_DIR}/${stem}_pb2_grpc.${ext})
    endif()
  endforeach()
endforeach()
set(_py_rpc_tmp ${CMAKE_CURRENT_BINARY_DIR}/python_google_rpc)
foreach(name status error_details)
  foreach(ext ${_py_exts})
    list(APPEND _py_outputs
      ${D2DELTA_PYTHON_DIR}/d2delta/_google_rpc/${name}_pb2.${ext})
  endforeach()
endforeach()
set(_py_rpc_types_args)
if(_py_typed)
  set(_py_rpc_types_args --mypy_out=${_py_rpc_tmp}
      --plugin=protoc-gen-mypy=${PROTOC_GEN_MYPY})
endif()
set(_py_private_rpc ${CMAKE_CURRENT_SOURCE_DIR}/python_private_rpc.cmake)
add_custom_command(
  OUTPUT ${_py_outputs}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${D2DELTA_PYTHON_DIR}
  # Earlier builds staged a top-level google/ here: it must not linger.
  COMMAND ${CMAKE_COMMAND} -E rm -rf ${_py_rpc_tmp} ${D2DELTA_PYTHON_DIR}/google
  COMMAND ${CMAKE_COMMAND} -E make_directory ${_py_rpc_tmp}
  COMMAND protobuf::protoc -I${CMAKE_CURRENT_SOURCE_DIR} -I${D2DELTA_GOOGLEAPIS_DIR}
          --python_out=${D2DELTA_PYTHON_DIR}
          --grpc_python_out=${D2DELTA_PYTHON_DIR}
          --plugin=protoc-gen-grpc_python=${GRPC_PYTHON_PLUGIN}
          ${_py_types_args} ${D2DELTA_PROTOS}
  COMMAND protobuf::protoc -I${D2DELTA_GOOGLEAPIS_DIR}
          --python_out=${_py_rpc_tmp} ${_py_rpc_types_args}
          ${GOOGLE_RPC_PROTOS}
  COMMAND ${CMAKE_COMMAND} -DGENERATED=${_py_rpc_tmp}
          -DPACKAGE=${D2DELTA_PYTHON_DIR} -DTYPED=${_py_typed}
          -P ${_py_private_rpc}
  DEPENDS ${D2DELTA_PROTOS} ${GOOGLE_RPC_PROTOS} ${_py_private_rpc}
  COMMENT "Generating Python stubs and their .pyi in ${D2DELTA_PYTHON_DIR}")
add_custom_target(d2delta_python_stubs ALL DEPENDS ${_py_outputs})

install(TARGETS d2delta_google_rpc_copy d2delta_google_rpc
                d2delta_proto_messages d2delta_proto EXPORT d2deltaTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/d2delta
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.pb.h")
install(DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/google
        DESTINATION ${D2DELTA_GOOGLEAPIS_INCLUDEDIR}
        FILES_MATCHING PATTERN "*.pb.h")
install(DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/grpc
        DESTINATION ${D2DELTA_GRPC_HEALTH_INCLUDEDIR}
        FILES_MATCHING PATTERN "*.pb.h")
install(DIRECTORY d2delta DESTINATION ${CMAKE_INSTALL_DATADIR}/d2delta/proto
        FILES_MATCHING PATTERN "*.proto")
endif()
add_subdirectory(yaml)
