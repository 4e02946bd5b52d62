# tools/: the offline command `hotgauge` (synth, calibrate, check-config, watch, ...).
file(GLOB HOTGAUGE_TOOL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(hotgauge ${HOTGAUGE_TOOL_SOURCES})
target_link_libraries(hotgauge PRIVATE hotgauge_common hotgauge_study hotgauge_pipeline hotgauge_config hotgauge_io hotgauge_core spdlog::spdlog
                      PkgConfig::MODBUS)
install(TARGETS hotgauge RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
