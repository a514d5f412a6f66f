d2delta_add_test(access_test access_test.cc d2delta::server)
d2delta_add_test(status_mapping_test status_mapping_test.cc d2delta::server)
d2delta_add_test(server_test server_test.cc d2delta::server d2delta::client)
d2delta_add_realtime_test(motion_service_test motion_service_test.cc d2delta::server
                          d2delta::sim)
# The same tests again on the recording backend of the test tree (one
# registration line, tests/runtime/recording_backend.h): every backend the
# server does not know plugs in the same way.
gtest_discover_tests(motion_service_test DISCOVERY_TIMEOUT 60
                     TEST_PREFIX "recording."
                     PROPERTIES RUN_SERIAL TRUE
                                ENVIRONMENT "D2DELTA_TEST_BACKEND=recording"
                                SKIP_REGULAR_EXPRESSION
                                "${D2DELTA_GTEST_SKIP_REGEX}")
d2delta_add_test(calibration_service_test calibration_service_test.cc d2delta::server)
d2delta_add_realtime_test(cell_service_test cell_service_test.cc d2delta::server)
d2delta_add_test(hand_over_test hand_over_test.cc d2delta::server d2delta::sim)
# The HTTP listener's internals (server/src/http), tested on their own.
d2delta_add_test(connect_protocol_test connect_protocol_test.cc d2delta::server)
target_include_directories(connect_protocol_test PRIVATE ${PROJECT_SOURCE_DIR}/server/src)
d2delta_add_test(elastic_pool_test elastic_pool_test.cc d2delta::server PkgConfig::HTTPLIB)
target_include_directories(elastic_pool_test PRIVATE ${PROJECT_SOURCE_DIR}/server/src)
# A Close that leaves a hold behind would hang: these fail in 2 minutes.
add_executable(connect_bridge_test connect_bridge_test.cc)
target_link_libraries(connect_bridge_test PRIVATE GTest::gtest_main d2delta::server)
target_include_directories(connect_bridge_test PRIVATE ${PROJECT_SOURCE_DIR}
                           ${PROJECT_SOURCE_DIR}/server/src)
d2delta_target_warnings(connect_bridge_test)
gtest_discover_tests(connect_bridge_test DISCOVERY_TIMEOUT 60
                     PROPERTIES TIMEOUT 120 SKIP_REGULAR_EXPRESSION
                                "${D2DELTA_GTEST_SKIP_REGEX}")
