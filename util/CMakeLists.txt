# d2delta::util: the small pieces every layer shares (error payloads, CSV
# tables, JSON string literals, whole-file reads, SHA-256 digests). It
# depends on Abseil (and OpenSSL's libcrypto for the digest) only, so the
# client and d2ctl use it without the core or the calibration library.
find_package(OpenSSL REQUIRED)

add_library(d2delta_util
  src/error_info.cc
  src/json_text.cc
  src/csv_table.cc
  src/file_text.cc
  src/sha256.cc)
add_library(d2delta::util ALIAS d2delta_util)
set_target_properties(d2delta_util PROPERTIES EXPORT_NAME util)
target_include_directories(d2delta_util
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(d2delta_util
  PUBLIC absl::status absl::statusor absl::strings
  PRIVATE absl::str_format OpenSSL::Crypto)
d2delta_target_warnings(d2delta_util)

install(TARGETS d2delta_util EXPORT d2deltaTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
