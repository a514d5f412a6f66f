# d2fuzz: structure-aware fuzzing of every RPC against an in-process server
# (tests/fuzz/rpc_fuzz.cc). The test command runs a fixed number of calls;
# docs/testing.md has the longer run.
add_executable(d2fuzz rpc_fuzz.cc motion_seeds.cc)
target_link_libraries(d2fuzz PRIVATE d2delta::server CLI11::CLI11)
d2delta_target_warnings(d2fuzz)
add_test(NAME rpc_fuzz_smoke COMMAND d2fuzz --iterations 3000 --seed 1)
set_tests_properties(rpc_fuzz_smoke PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE)
