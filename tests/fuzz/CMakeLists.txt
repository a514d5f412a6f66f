# d2fuzz: structure-aware fuzzing of every RPC against an in-process server
# (tests/fuzz/rpc_fuzz.cc). The test command runs a fixed number of calls;
# docs/dev/testing.md has the longer run.
add_executable(d2fuzz rpc_fuzz.cc motion_seeds.cc http_fuzz.cc)
target_link_libraries(d2fuzz PRIVATE d2delta::server CLI11::CLI11
                      PkgConfig::HTTPLIB)
d2delta_target_warnings(d2fuzz)
add_test(NAME rpc_fuzz_smoke COMMAND d2fuzz --iterations 3000 --seed 1)
set_tests_properties(rpc_fuzz_smoke PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE)
# The same over the HTTP listener (Connect): every encoding, broken bodies.
add_test(NAME http_fuzz_smoke COMMAND d2fuzz --http --iterations 400 --seed 2)
set_tests_properties(http_fuzz_smoke PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE)
