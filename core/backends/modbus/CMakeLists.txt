# d2delta::modbus: the real-hardware backend (servo drives with CiA 402
# semantics over Modbus TCP/RTU, libmodbus) and a fake drive that serves the
# same registers for tests and demos. Depends on d2delta::core and, for its
# configuration section, the config schema's messages; no gRPC.
# docs/backends.md.
find_package(PkgConfig REQUIRED)
# GLOBAL: the tests use libmodbus directly as a client of the fake drive.
pkg_check_modules(LIBMODBUS REQUIRED IMPORTED_TARGET GLOBAL libmodbus)

add_library(d2delta_modbus
  src/register_map.cc
  src/cia402.cc
  src/modbus_backend.cc
  src/modbus_options.cc
  src/io_cycle.cc
  src/bus_log.cc
  src/modbus_link.cc
  src/drive_channel.cc
  src/drive_sequencer.cc
  src/modbus_registration.cc
)
add_library(d2delta::modbus ALIAS d2delta_modbus)
set_target_properties(d2delta_modbus PROPERTIES
  EXPORT_NAME modbus OUTPUT_NAME d2delta_modbus)
target_include_directories(d2delta_modbus
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE src)
target_link_libraries(d2delta_modbus
  PUBLIC d2delta::core absl::status absl::statusor
  PRIVATE PkgConfig::LIBMODBUS absl::strings d2delta::proto_messages
          d2delta::config_yaml)
d2delta_target_warnings(d2delta_modbus)

# The fake drive (tests, d2fakedrive, deploy/modbus-fake.yaml).
add_library(d2delta_modbus_fake
  fake/fake_drive.cc
  fake/drive_model.cc
  fake/bus_server.cc
  fake/rtu_frame.cc
)
add_library(d2delta::modbus_fake ALIAS d2delta_modbus_fake)
target_include_directories(d2delta_modbus_fake PRIVATE src fake)
target_link_libraries(d2delta_modbus_fake
  PUBLIC d2delta::modbus
  PRIVATE PkgConfig::LIBMODBUS absl::strings absl::str_format)
d2delta_target_warnings(d2delta_modbus_fake)

add_executable(d2fakedrive fake/d2fakedrive_main.cc)
target_link_libraries(d2fakedrive PRIVATE d2delta::modbus_fake CLI11::CLI11)
d2delta_target_warnings(d2fakedrive)
