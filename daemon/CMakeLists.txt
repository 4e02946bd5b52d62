# daemon/: the hotgauged executable. It shares the option parser, the exit codes and the engine's
# construction with the offline tool (common/).
# The systemd side (notify protocol, watchdog decision) is a small library of its own: no OpenCV,
# so its unit tests build in seconds (tests/daemon/test_notify*.cpp, test_watchdog*.cpp).
add_library(hotgauge_service STATIC sd_notify.cpp watchdog.cpp)
target_include_directories(hotgauge_service PUBLIC ${PROJECT_SOURCE_DIR})
file(GLOB HOTGAUGE_DAEMON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER HOTGAUGE_DAEMON_SOURCES EXCLUDE REGEX "/(sd_notify|watchdog)\\.cpp$")
add_executable(hotgauged ${HOTGAUGE_DAEMON_SOURCES})
target_link_libraries(hotgauged PRIVATE hotgauge_common hotgauge_service hotgauge_pipeline hotgauge_config hotgauge_io hotgauge_core
                      spdlog::spdlog)
install(TARGETS hotgauged RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
