# d2delta::sim: the simulated robot (core::SimBackend) registered as the
# "sim" backend, with the reader of its configuration section.
add_library(d2delta_sim src/sim_registration.cc)
add_library(d2delta::sim ALIAS d2delta_sim)
set_target_properties(d2delta_sim PROPERTIES EXPORT_NAME sim)
target_include_directories(d2delta_sim
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(d2delta_sim
  PUBLIC d2delta::core
  PRIVATE d2delta::proto_messages d2delta::config_yaml absl::strings)
d2delta_target_warnings(d2delta_sim)
install(TARGETS d2delta_sim EXPORT d2deltaTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
