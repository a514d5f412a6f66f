add_executable(bench_kinematics kinematics_bench.cc)
target_link_libraries(bench_kinematics PRIVATE d2delta::core benchmark::benchmark)
d2delta_target_warnings(bench_kinematics)

add_executable(bench_rpc rpc_bench.cc)
target_link_libraries(bench_rpc PRIVATE d2delta::server d2delta::client
                      benchmark::benchmark)
d2delta_target_warnings(bench_rpc)

# FK and Stop while hand-overs pile up (issue 16; docs/dev/performance.md).
add_executable(bench_hand_over hand_over_bench.cc)
target_link_libraries(bench_hand_over PRIVATE d2delta::server
                      benchmark::benchmark)
d2delta_target_warnings(bench_hand_over)

add_executable(bench_rpc_memory rpc_memory.cc)
target_link_libraries(bench_rpc_memory PRIVATE d2delta::client)
d2delta_target_warnings(bench_rpc_memory)

add_executable(bench_loop_timing loop_timing.cc)
target_link_libraries(bench_loop_timing PRIVATE d2delta::server d2delta::proto)
d2delta_target_warnings(bench_loop_timing)

add_executable(bench_planning planning_bench.cc)
target_link_libraries(bench_planning PRIVATE d2delta::core benchmark::benchmark)
d2delta_target_warnings(bench_planning)

# Calibration fit against scipy (bench/scipy_calibration.py). The fits'
# predictions are compared with the library's internal model FK
# (calibration/src/model_fk.h, header only).
add_executable(bench_calibration calibration_bench.cc)
target_include_directories(bench_calibration PRIVATE
  ${PROJECT_SOURCE_DIR}/calibration/src)
target_link_libraries(bench_calibration PRIVATE d2delta::calibration
                      benchmark::benchmark)
d2delta_target_warnings(bench_calibration)

# Modbus bus cycle on loopback TCP with two in-process fake drives, against a
# raw libmodbus round trip. --wrap timestamps every libmodbus request of the
# executable (the backend's static library included) without changing the
# library: bench/modbus_bus_bench.cc.
add_executable(bench_modbus_bus modbus_bus_bench.cc)
target_link_libraries(bench_modbus_bus PRIVATE d2delta::modbus
                      d2delta::modbus_fake PkgConfig::LIBMODBUS
                      benchmark::benchmark)
target_link_options(bench_modbus_bus PRIVATE
  LINKER:--wrap=modbus_read_registers
  LINKER:--wrap=modbus_write_register
  LINKER:--wrap=modbus_write_registers)
d2delta_target_warnings(bench_modbus_bus)

# d2load: load and soak test against a d2deltad it starts (bench/d2load.cc;
# docs/dev/performance.md, Soak). A short run is part of the test command.
add_executable(d2load d2load.cc)
target_link_libraries(d2load PRIVATE d2delta::client d2delta::core
                      CLI11::CLI11 PkgConfig::HTTPLIB)
d2delta_target_warnings(d2load)
