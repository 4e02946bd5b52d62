# core/: pure algorithms (camera model, renderer, calibration, measurement, the FFT fuser). No
# threads of its own beyond data-parallel loops, no I/O, no YAML. The fusion study is study/.
file(GLOB_RECURSE HOTGAUGE_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(hotgauge_core STATIC ${HOTGAUGE_CORE_SOURCES})
target_include_directories(hotgauge_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hotgauge_core PUBLIC ${OpenCV_LIBS} Eigen3::Eigen Threads::Threads)
if(NOT HOTGAUGE_SANITIZE STREQUAL "")
  # The scene renderer (ray tracing every supersampled pixel of every rendered frame) was ~70 % of
  # a sanitized measurement test at -O1 (perf): fully optimised there, still instrumented.
  file(GLOB HOTGAUGE_SYNTH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/synth/*.cpp)
  set_source_files_properties(${HOTGAUGE_SYNTH_SOURCES} PROPERTIES COMPILE_OPTIONS -O3)
endif()
