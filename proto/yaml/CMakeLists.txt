# d2delta::config_yaml: YAML configuration text into config-schema messages
# (the server's file, each backend's section). protobuf + yaml-cpp, no gRPC.
find_package(yaml-cpp REQUIRED)
add_library(d2delta_config_yaml src/yaml_message.cc)
add_library(d2delta::config_yaml ALIAS d2delta_config_yaml)
set_target_properties(d2delta_config_yaml PROPERTIES EXPORT_NAME config_yaml)
target_include_directories(d2delta_config_yaml
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(d2delta_config_yaml
  PUBLIC protobuf::libprotobuf absl::status absl::strings d2delta::util
  PRIVATE yaml-cpp)
d2delta_target_warnings(d2delta_config_yaml)
install(TARGETS d2delta_config_yaml EXPORT d2deltaTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
