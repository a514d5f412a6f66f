foreach(unit geometry kinematics differential singularity workspace
        workspace_boundary path_check batch_kinematics error_info
        sim_backend jerk_profile tool_path trajectory controller lease
        controller_allocation controller_threads loop_timing frames
        speed_override jog edge_hold)
  d2delta_add_test(${unit}_test ${unit}_test.cc d2delta::core)
endforeach()
# Tests of internal headers (core/src).
d2delta_add_test(speed_profile_test speed_profile_test.cc d2delta::core)
target_include_directories(speed_profile_test PRIVATE ${PROJECT_SOURCE_DIR}/core/src)
