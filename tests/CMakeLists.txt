# tests/: one GoogleTest binary per module folder (tests/<module>/test_*.cpp).
find_package(GTest REQUIRED)
include(GoogleTest)
foreach(module core config io tools)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/test_*.cpp)
  if(sources)
    add_executable(test_${module} ${sources})
    target_link_libraries(test_${module} PRIVATE hotgauge_config hotgauge_io hotgauge_core GTest::gtest_main)
    target_compile_definitions(test_${module} PRIVATE
      HOTGAUGE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      HOTGAUGE_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared"
      HOTGAUGE_TOOL="$<TARGET_FILE:hotgauge>")
    add_dependencies(test_${module} hotgauge)
    gtest_discover_tests(test_${module} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
  endif()
endforeach()
