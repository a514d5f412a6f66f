# d2delta::core: geometry, kinematics, workspace. No gRPC, no protobuf.
add_library(d2delta_core
  src/types.cc
  src/geometry.cc
  src/kinematics.cc
  src/differential.cc
  src/singularity.cc
  src/constraint_model.cc
  src/path_check.cc
  src/workspace.cc
  src/workspace_boundary.cc
  src/inscribed_rectangle.cc
)
add_library(d2delta::core ALIAS d2delta_core)
set_target_properties(d2delta_core PROPERTIES EXPORT_NAME core OUTPUT_NAME d2delta_core)
target_include_directories(d2delta_core
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE src)
target_link_libraries(d2delta_core PUBLIC absl::status absl::statusor absl::strings absl::str_format)
d2delta_target_warnings(d2delta_core)

add_executable(d2kin tools/d2kin_main.cc)
target_link_libraries(d2kin PRIVATE d2delta::core CLI11::CLI11)
d2delta_target_warnings(d2kin)

install(TARGETS d2delta_core d2kin EXPORT d2deltaTargets
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
