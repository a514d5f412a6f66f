include(${PROJECT_SOURCE_DIR}/cmake/D2deltaTesting.cmake)

add_subdirectory(core)
add_subdirectory(server)
add_subdirectory(client)
add_subdirectory(calibration)
add_subdirectory(modbus)
add_subdirectory(fuzz)
