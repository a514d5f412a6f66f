# d2delta::builtin_backends: d2deltad's list of backends (one line each in
# src/builtin_backends.cc). Not installed: it is d2deltad's composition, and
# d2delta::modbus is not exported.
add_library(d2delta_builtin_backends src/builtin_backends.cc)
add_library(d2delta::builtin_backends ALIAS d2delta_builtin_backends)
set_target_properties(d2delta_builtin_backends PROPERTIES
  EXPORT_NAME builtin_backends)
target_include_directories(d2delta_builtin_backends
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(d2delta_builtin_backends
  PUBLIC d2delta::core
  PRIVATE d2delta::sim d2delta::modbus)
d2delta_target_warnings(d2delta_builtin_backends)
