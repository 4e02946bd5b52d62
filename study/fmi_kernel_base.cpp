// FMI's window kernel for the baseline instruction set (SSE2 on x86-64, or the target's own
// 128-bit vectors): 2 doubles per lane vector. Always built; the fallback everywhere.
#define HOTGAUGE_FMI_LANES 2
#define HOTGAUGE_FMI_ISA base
#define HOTGAUGE_FMI_SUFFIX Base
#include "study/fmi_kernel.inc"
