file(GLOB tagnav_cli_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
add_executable(tagnav_cli ${tagnav_cli_sources})
set_target_properties(tagnav_cli PROPERTIES OUTPUT_NAME tagnav)
target_link_libraries(tagnav_cli PRIVATE tagnav::tagnav CLI11::CLI11 nlohmann_json::nlohmann_json tagnav::warnings tagnav::sanitize)
