# Frozen replay cases (tests/replay/README.md): each case folder is one ctest that replays its
# recording through the real daemon and compares the CSV with the case's expected.csv.
# `cmake --build build --target regress-rebuild` regenerates every expectation and prints the diff.
file(GLOB case_calibrations CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/cal.yaml)
set(rebuild_commands)
foreach(cal ${case_calibrations})
  get_filename_component(case_dir ${cal} DIRECTORY)
  get_filename_component(case ${case_dir} NAME)
  set(run ${CMAKE_CURRENT_SOURCE_DIR}/run_case $<TARGET_FILE:hotgauged> $<TARGET_FILE:hotgauge> ${case_dir}
      ${CMAKE_CURRENT_BINARY_DIR}/${case})
  add_test(NAME replay.${case} COMMAND ${run})
  set_tests_properties(replay.${case} PROPERTIES TIMEOUT 600 LABELS replay)
  list(APPEND rebuild_commands COMMAND ${run} --rebuild)
endforeach()
add_custom_target(regress-rebuild ${rebuild_commands} DEPENDS hotgauged hotgauge
                  COMMENT "Regenerating the replay cases' expected.csv (commit the change with the reason)"
                  VERBATIM)
