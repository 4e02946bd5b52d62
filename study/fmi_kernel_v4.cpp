// FMI's window kernel for AVX-512 (x86-64-v4): 8 doubles per lane vector. Built with
// -march=x86-64-v4 (core/CMakeLists.txt); study/metrics.cpp calls it only on such a CPU.
#define HOTGAUGE_FMI_LANES 8
#define HOTGAUGE_FMI_ISA v4
#define HOTGAUGE_FMI_SUFFIX V4
#include "study/fmi_kernel.inc"
