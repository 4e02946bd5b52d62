# tests/: one GoogleTest binary per module folder (tests/<module>/test_*.cpp).
find_package(GTest REQUIRED)
include(GoogleTest)
foreach(module core config io pipeline tools)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/test_*.cpp)
  if(sources)
    add_executable(test_${module} ${sources})
    if(module STREQUAL "pipeline")
      # The rings and stages alone, so the ThreadSanitizer build of them stays small.
      target_link_libraries(test_${module} PRIVATE Threads::Threads GTest::gtest_main)
      target_include_directories(test_${module} PRIVATE ${PROJECT_SOURCE_DIR})
    else()
      target_link_libraries(test_${module} PRIVATE hotgauge_config hotgauge_io hotgauge_core GTest::gtest_main)
      add_dependencies(test_${module} hotgauge)  # the tool tests run the binary
    endif()
    target_compile_definitions(test_${module} PRIVATE
      HOTGAUGE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      HOTGAUGE_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared"
      HOTGAUGE_TOOL="$<TARGET_FILE:hotgauge>")
    gtest_discover_tests(test_${module} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
  endif()
endforeach()
