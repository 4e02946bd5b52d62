# study/: the fusion study of docs/fusion.md (DWT fusion, the seven no-reference metrics and FMI's
# window kernels, the method chooser `hotgauge fuse` and `hotgauge evaluate` use). The product's
# measurement does not use it: linked by the tool and the benches only.
file(GLOB HOTGAUGE_STUDY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
# FMI's window kernel is built once per instruction set, each with whole native vectors (8, 4 or
# 2 doubles), and metrics.cpp picks the widest the CPU has at run time (docs/fusion.md). With GCC
# on x86-64: AVX-512 (x86-64-v4), AVX2 (x86-64-v3) and the baseline; elsewhere the baseline alone.
set(HOTGAUGE_FMI_V4 ${CMAKE_CURRENT_SOURCE_DIR}/fmi_kernel_v4.cpp)
set(HOTGAUGE_FMI_V3 ${CMAKE_CURRENT_SOURCE_DIR}/fmi_kernel_v3.cpp)
set(HOTGAUGE_FMI_BASE ${CMAKE_CURRENT_SOURCE_DIR}/fmi_kernel_base.cpp)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  set(HOTGAUGE_FMI_DISPATCH 1)
  set_source_files_properties(${HOTGAUGE_FMI_V4} PROPERTIES COMPILE_OPTIONS "-march=x86-64-v4;-fno-math-errno")
  set_source_files_properties(${HOTGAUGE_FMI_V3} PROPERTIES COMPILE_OPTIONS "-march=x86-64-v3;-fno-math-errno")
else()
  set(HOTGAUGE_FMI_DISPATCH 0)
  list(REMOVE_ITEM HOTGAUGE_STUDY_SOURCES ${HOTGAUGE_FMI_V4} ${HOTGAUGE_FMI_V3})
endif()
set_source_files_properties(${HOTGAUGE_FMI_BASE} PROPERTIES COMPILE_OPTIONS -fno-math-errno)
# -fno-math-errno on FMI's kernel files (above) and metrics.cpp: the kernel takes a square root
# per lane of every window pair, AG one per pixel; with errno semantics each is a compare and a
# possible libm call, and around that call GCC kept the kernel's vector state in memory. sqrt is
# correctly rounded either way and no other libm result changes: the values stay bit-identical.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/metrics.cpp PROPERTIES COMPILE_OPTIONS -fno-math-errno
                            COMPILE_DEFINITIONS HOTGAUGE_FMI_DISPATCH=${HOTGAUGE_FMI_DISPATCH})
add_library(hotgauge_study STATIC ${HOTGAUGE_STUDY_SOURCES})
target_link_libraries(hotgauge_study PUBLIC hotgauge_core)
