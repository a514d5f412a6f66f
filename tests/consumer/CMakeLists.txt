# A project of a user's, built against an installed d2delta
# (scripts/consumer-test.sh): find_package(d2delta) must give every target
# the README lists, with all their dependencies, from the install prefix
# alone. With -DOWN_GOOGLE_RPC=ON it brings its own google.rpc library, as
# a program linking googleapis would, and tells d2delta to use it.
cmake_minimum_required(VERSION 3.22)
project(d2delta_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

option(OWN_GOOGLE_RPC "Link our own google/rpc messages instead of d2delta's"
       OFF)
if(OWN_GOOGLE_RPC)
  find_package(Protobuf REQUIRED)
  # The user's copy: google/rpc/{status,error_details}.proto compiled here,
  # as a shared library (the case where two copies would both register).
  set(_rpc ${CMAKE_CURRENT_BINARY_DIR}/rpc)
  file(MAKE_DIRECTORY ${_rpc})  # an include directory must exist when used
  set(_srcs ${_rpc}/google/rpc/status.pb.cc ${_rpc}/google/rpc/error_details.pb.cc)
  add_custom_command(OUTPUT ${_srcs}
    COMMAND protobuf::protoc -I${GOOGLEAPIS_DIR} --cpp_out=${_rpc}
            ${GOOGLEAPIS_DIR}/google/rpc/status.proto
            ${GOOGLEAPIS_DIR}/google/rpc/error_details.proto)
  add_library(my_google_rpc SHARED ${_srcs})
  target_include_directories(my_google_rpc PUBLIC ${_rpc})
  target_link_libraries(my_google_rpc PUBLIC protobuf::libprotobuf)
  set(D2DELTA_GOOGLE_RPC_TARGET my_google_rpc)
endif()

find_package(d2delta 1.0 REQUIRED)

add_executable(consumer consumer.cc)
target_link_libraries(consumer PRIVATE d2delta::client d2delta::core
                                       d2delta::calibration)
if(OWN_GOOGLE_RPC)
  # The user's own code uses its google.rpc library too.
  target_link_libraries(consumer PRIVATE my_google_rpc)
endif()
