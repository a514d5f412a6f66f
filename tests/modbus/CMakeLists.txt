# d2delta::modbus: the pure pieces (register map, scaling, CiA 402), the fake
# drive, and the backend against the fake drive.
d2delta_add_test(register_map_test register_map_test.cc d2delta::modbus)
d2delta_add_test(cia402_test cia402_test.cc d2delta::modbus)
d2delta_add_test(fake_drive_test fake_drive_test.cc d2delta::modbus_fake
                 PkgConfig::LIBMODBUS)
d2delta_add_realtime_test(modbus_backend_test modbus_backend_test.cc
                          d2delta::modbus d2delta::modbus_fake)
d2delta_add_test(drive_sequencer_test drive_sequencer_test.cc d2delta::modbus)
