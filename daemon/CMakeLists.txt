# daemon/: the hotgauged executable (issue "real-time daemon"). Empty until then.
file(GLOB HOTGAUGE_DAEMON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(HOTGAUGE_DAEMON_SOURCES)
  add_executable(hotgauged ${HOTGAUGE_DAEMON_SOURCES})
  target_link_libraries(hotgauged PRIVATE hotgauge_config hotgauge_io hotgauge_core)
endif()
