// FMI's window kernel for AVX2 and FMA (x86-64-v3): 4 doubles per lane vector. Built with
// -march=x86-64-v3 (core/CMakeLists.txt); study/metrics.cpp calls it only on such a CPU.
#define HOTGAUGE_FMI_LANES 4
#define HOTGAUGE_FMI_ISA v3
#define HOTGAUGE_FMI_SUFFIX V3
#include "study/fmi_kernel.inc"
