# d2delta::core: geometry, kinematics, workspace. No gRPC, no protobuf.
add_library(d2delta_core
  src/types.cc
  src/geometry.cc
  src/kinematics.cc
  src/differential.cc
  src/singularity.cc
  src/constraint_model.cc
  src/path_check.cc
  src/edges.cc
  src/workspace.cc
  src/workspace_boundary.cc
  src/inscribed_rectangle.cc
  src/batch_kinematics.cc
  src/clock.cc
  src/sim_backend.cc
  src/backend_registry.cc
  src/jerk_profile.cc
  src/tool_path.cc
  src/motion_math.cc
  src/jog.cc
  src/speed_override.cc
  src/speed_profile.cc
  src/trajectory.cc
  src/motion.cc
  src/controller.cc
  src/loop_timing.cc
  src/lease.cc
  src/frames.cc
)
add_library(d2delta::core ALIAS d2delta_core)
set_target_properties(d2delta_core PROPERTIES EXPORT_NAME core OUTPUT_NAME d2delta_core)
target_include_directories(d2delta_core
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE src)
target_link_libraries(d2delta_core PUBLIC d2delta::util absl::status absl::statusor absl::strings
                      absl::str_format absl::span)
d2delta_target_warnings(d2delta_core)

add_executable(d2kin tools/d2kin_main.cc)
target_link_libraries(d2kin PRIVATE d2delta::core CLI11::CLI11)
d2delta_target_warnings(d2kin)

install(TARGETS d2delta_core d2kin EXPORT d2deltaTargets
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

# The batch kernel is written to vectorise: -O3 turns on the vectoriser's
# full cost model, -fno-math-errno lets sqrt stay an instruction (we never
# read errno), -fno-trapping-math lets comparisons be evaluated for every
# lane (we never enable floating-point traps). All portable; no -march.
set_source_files_properties(src/batch_kinematics.cc PROPERTIES
  COMPILE_OPTIONS "-O3;-fno-math-errno;-fno-trapping-math")
