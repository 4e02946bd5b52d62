# config/: the only module that includes yaml-cpp. Typed, validated, immutable configuration
# and the calibration file.
file(GLOB_RECURSE HOTGAUGE_CONFIG_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(hotgauge_config STATIC ${HOTGAUGE_CONFIG_SOURCES} ${PROJECT_SOURCE_DIR}/core/camera.h)
target_include_directories(hotgauge_config PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hotgauge_config PUBLIC hotgauge_core PRIVATE PkgConfig::YAMLCPP)
set_target_properties(hotgauge_config PROPERTIES LINKER_LANGUAGE CXX)
