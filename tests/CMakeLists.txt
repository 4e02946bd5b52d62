# tests/: one GoogleTest binary per module folder (tests/<module>/test_*.cpp).
find_package(GTest REQUIRED)
include(GoogleTest)
# What a process run on the fake V4L2 cameras preloads (the shim is built below).
set(v4l2_preload "$<TARGET_FILE:hotgauge_fake_v4l2>")
if(HOTGAUGE_SANITIZE STREQUAL "address")
  # ASan insists on coming first among the loaded libraries: preload its runtime before the shim.
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so
                  OUTPUT_VARIABLE asan_runtime OUTPUT_STRIP_TRAILING_WHITESPACE)
  set(v4l2_preload "${asan_runtime}:${v4l2_preload}")
endif()
# The small station the tool and daemon tests share (tests/support/station.h), rendered and
# calibrated once per ctest run by the real binary instead of once in every test process.
set(test_station "${CMAKE_CURRENT_BINARY_DIR}/station")
add_test(NAME render_station COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/support/render_station $<TARGET_FILE:hotgauge>
         ${test_station})
set_tests_properties(render_station PROPERTIES FIXTURES_SETUP station TIMEOUT 900)
# The intrinsics the core's synthetic measurement tests calibrate, shared by their processes within
# one run (tests/core/measure_synth_harness.h); forgotten as each run starts.
set(test_intrinsics "${CMAKE_CURRENT_BINARY_DIR}/intrinsics")
add_test(NAME forget_intrinsics COMMAND ${CMAKE_COMMAND} -E rm -rf ${test_intrinsics})
set_tests_properties(forget_intrinsics PROPERTIES FIXTURES_SETUP intrinsics)
foreach(module core study config io pipeline tools daemon)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/test_*.cpp)
  list(FILTER sources EXCLUDE REGEX "/test_modbus[^/]*\\.cpp$")  # test_modbus, below
  if(module STREQUAL "daemon")
    # The notifier and watchdog unit tests are test_service (below): they need no daemon binary.
    list(FILTER sources EXCLUDE REGEX "/test_(notify|watchdog)[^/]*\\.cpp$")
  endif()
  if(sources)
    add_executable(test_${module} ${sources})
    if(module STREQUAL "pipeline")
      # The rings and the stages with the real engine and sources; scripts/test also runs these
      # under ThreadSanitizer (no tool binary needed, so that build stays smaller).
      target_link_libraries(test_${module} PRIVATE hotgauge_pipeline hotgauge_config hotgauge_io hotgauge_core
                            GTest::gtest_main)
    elseif(module STREQUAL "study")
      target_link_libraries(test_${module} PRIVATE hotgauge_study hotgauge_io GTest::gtest_main)
    else()
      target_link_libraries(test_${module} PRIVATE hotgauge_config hotgauge_io hotgauge_core GTest::gtest_main)
      add_dependencies(test_${module} hotgauge)  # the tool tests run the binary
    endif()
    if(module STREQUAL "core")
      # The cv::dft fusion the product's FftFuser is held to (tests/support/fft_fusion_reference.h).
      target_sources(test_${module} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support/fft_fusion_reference.cpp)
    endif()
    if(module STREQUAL "tools")
      # test_watch: `hotgauge watch` against the pymodbus stand-in (tests/modbus) and a real hotgauged.
      add_dependencies(test_${module} hotgauged)
      target_compile_definitions(test_${module} PRIVATE HOTGAUGE_DAEMON="$<TARGET_FILE:hotgauged>"
                                 HOTGAUGE_MODBUS_SCRIPTS="${CMAKE_CURRENT_SOURCE_DIR}/modbus")
    endif()
    if(module STREQUAL "daemon")
      # Runs the real hotgauged, on replays and on the fake V4L2 cameras (defined below), read by
      # mbpoll and pymodbus (tests/modbus).
      add_dependencies(test_${module} hotgauged hotgauge_fake_v4l2)
      target_compile_definitions(test_${module} PRIVATE HOTGAUGE_DAEMON="$<TARGET_FILE:hotgauged>"
                                 HOTGAUGE_FAKE_V4L2_PRELOAD="${v4l2_preload}"
                                 HOTGAUGE_MODBUS_SCRIPTS="${CMAKE_CURRENT_SOURCE_DIR}/modbus")
    endif()
    target_compile_definitions(test_${module} PRIVATE
      HOTGAUGE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      HOTGAUGE_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"  # reference data (data/README.md)
      HOTGAUGE_TOOL="$<TARGET_FILE:hotgauge>")
    if(module STREQUAL "tools" OR module STREQUAL "daemon")
      gtest_discover_tests(test_${module} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 FIXTURES_REQUIRED station
                           ENVIRONMENT "HOTGAUGE_TEST_STATION=${test_station}")
    elseif(module STREQUAL "core")
      gtest_discover_tests(test_${module} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 FIXTURES_REQUIRED intrinsics
                           ENVIRONMENT "HOTGAUGE_TEST_INTRINSICS=${test_intrinsics}")
    else()
      gtest_discover_tests(test_${module} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
    endif()
  endif()
endforeach()

# The fake V4L2 device (an LD_PRELOAD shim, docs/cameras.md) and the V4L2 source tests run under it:
# each case is its own process, so every one preloads the shim and configures its own devices.
add_library(hotgauge_fake_v4l2 SHARED fakev4l2/fake_v4l2.cpp)
target_include_directories(hotgauge_fake_v4l2 PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(hotgauge_fake_v4l2 PRIVATE opencv_core opencv_imgproc opencv_imgcodecs ${CMAKE_DL_LIBS})
file(GLOB v4l2_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/v4l2/test_*.cpp)
add_executable(test_v4l2 ${v4l2_test_sources})
target_link_libraries(test_v4l2 PRIVATE hotgauge_io GTest::gtest ${CMAKE_DL_LIBS})
add_dependencies(test_v4l2 hotgauge_fake_v4l2)
target_compile_definitions(test_v4l2 PRIVATE HOTGAUGE_FAKE_V4L2_LIB="$<TARGET_FILE:hotgauge_fake_v4l2>")
gtest_discover_tests(test_v4l2 DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 ENVIRONMENT "LD_PRELOAD=${v4l2_preload}")

# The Modbus transport (docs/modbus.md) against our own raw-socket clients and the third-party mbpoll and
# pymodbus (Debian's, run with /usr/bin/python3 so a pyenv or venv python does not hide them). Built on
# hotgauge_modbus alone, so its ASan build is small.
file(GLOB modbus_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/io/test_modbus*.cpp)
add_executable(test_modbus ${modbus_test_sources})
target_include_directories(test_modbus PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(test_modbus PRIVATE hotgauge_modbus GTest::gtest_main)
target_compile_definitions(test_modbus PRIVATE HOTGAUGE_MODBUS_SCRIPTS="${CMAKE_CURRENT_SOURCE_DIR}/modbus")
gtest_discover_tests(test_modbus DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# The systemd side of the daemon alone (daemon/sd_notify, daemon/watchdog): a NOTIFY_SOCKET the
# test owns (daemon/notify_listener.h) and synthetic counters; no OpenCV, no daemon binary.
file(GLOB service_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/daemon/test_notify*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/daemon/test_watchdog*.cpp)
add_executable(test_service ${service_test_sources})
target_link_libraries(test_service PRIVATE hotgauge_service GTest::gtest_main Threads::Threads)
gtest_discover_tests(test_service DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)

# No heap allocation per pair in steady state (issue #5): the engine's steps and the FFT fuser with
# the malloc family interposed in this binary alone (tests/alloc); its cases skip in sanitizer
# builds, whose runtime owns malloc. ENABLE_EXPORTS: function names in the stacks it reports.
add_executable(test_alloc ${CMAKE_CURRENT_SOURCE_DIR}/alloc/test_steady_state_allocations.cpp)
target_link_libraries(test_alloc PRIVATE hotgauge_core GTest::gtest_main)
target_compile_definitions(test_alloc PRIVATE HOTGAUGE_SANITIZE_BUILD="${HOTGAUGE_SANITIZE}")
set_target_properties(test_alloc PROPERTIES ENABLE_EXPORTS ON)
gtest_discover_tests(test_alloc DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# Frozen replay cases through the real daemon (tests/replay/README.md).
add_subdirectory(replay)
