d2delta_add_realtime_test(client_motion_test client_motion_test.cc d2delta::client
  d2delta::server)
