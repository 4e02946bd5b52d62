# common/: what both programs share above the libraries: the option parser, the exit-code table
# (one for hotgauge and hotgauged, docs/operations.md) and the engine built from a config.
add_library(hotgauge_common STATIC args.cpp engine.cpp)
target_include_directories(hotgauge_common PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hotgauge_common PUBLIC hotgauge_config hotgauge_io hotgauge_core)
