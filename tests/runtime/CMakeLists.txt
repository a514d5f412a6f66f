# One test binary per unit of d2delta::runtime: no gRPC here (the runtime
# has none), so these also run in the ThreadSanitizer step.
d2delta_add_test(audit_log_test audit_log_test.cc d2delta::runtime)
d2delta_add_test(config_test config_test.cc d2delta::runtime d2delta::sim
                 d2delta::modbus)
d2delta_add_test(calibration_jobs_test calibration_jobs_test.cc
                 d2delta::runtime)
d2delta_add_test(cell_store_test cell_store_test.cc d2delta::runtime)
d2delta_add_test(motion_runtime_test motion_runtime_test.cc d2delta::runtime
                 d2delta::sim)
# State files written by the server before the runtime layer (data/).
d2delta_add_test(state_files_test state_files_test.cc d2delta::runtime)
target_compile_definitions(state_files_test PRIVATE
  D2DELTA_RUNTIME_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
d2delta_add_test(ticker_test ticker_test.cc d2delta::runtime)
d2delta_add_test(geometry_versions_test geometry_versions_test.cc
                 d2delta::runtime)
d2delta_add_test(request_ids_test request_ids_test.cc d2delta::runtime)
