# bench/: one executable per benchmark; each prints figure, target and ratio against a baseline.
file(GLOB HOTGAUGE_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${HOTGAUGE_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  # bench_modbus too: its setpoint-writer run serves the real register map (pipeline/plc_interface.h).
  target_link_libraries(${name} PRIVATE hotgauge_pipeline hotgauge_config hotgauge_io hotgauge_core)
  if(name STREQUAL "bench_fusion")
    # The study's methods and metrics, and the cv::dft reference fusion as the same-run baseline.
    target_link_libraries(${name} PRIVATE hotgauge_study)
    target_sources(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/support/fft_fusion_reference.cpp)
  endif()
endforeach()
