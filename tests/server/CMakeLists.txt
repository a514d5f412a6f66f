d2delta_add_test(config_test config_test.cc d2delta::server)
d2delta_add_test(server_test server_test.cc d2delta::server d2delta::client)
d2delta_add_realtime_test(motion_service_test motion_service_test.cc d2delta::server)
d2delta_add_test(calibration_service_test calibration_service_test.cc d2delta::server)
