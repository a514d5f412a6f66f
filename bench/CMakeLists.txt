add_executable(bench_kinematics kinematics_bench.cc)
target_link_libraries(bench_kinematics PRIVATE d2delta::core benchmark::benchmark)
d2delta_target_warnings(bench_kinematics)
