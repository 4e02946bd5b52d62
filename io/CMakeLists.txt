# io/: files, devices and network (recordings, calibration shots, atomic writes; later V4L2, Modbus).
file(GLOB_RECURSE HOTGAUGE_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(hotgauge_io STATIC ${HOTGAUGE_IO_SOURCES})
target_include_directories(hotgauge_io PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hotgauge_io PUBLIC hotgauge_core spdlog::spdlog)
