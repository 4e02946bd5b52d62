// Internal to core/fusion: FMI's window kernel, built once per instruction set and chosen at run
// time (study/fmi_kernel.inc; docs/fusion.md, "How FMI is computed").
#pragma once

#include <span>

namespace hotgauge::fusion::detail {

// Sum over the whole windows centred on one row of (FMI(A,F) + FMI(B,F)) / 2: ra[dr], rb[dr],
// rf[dr] are the integer feature rows p - w + dr of the two sources and the fused image (padded
// past the image's width N to at least kFmiRowPadding + 2w entries), lg the log2 table of the
// integers (metrics.cpp).
using FmiRowSum = double (*)(const int* const* ra, const int* const* rb, const int* const* rf, int w, int N,
                             const double* lg);

inline constexpr int kFmiRowPadding = 8;  // the most lanes of any build

struct FmiKernel {
    const char* isa;  // "x86-64-v4", "x86-64-v3", "baseline"
    int lanes;        // doubles per lane vector
    FmiRowSum rowSum;
    double (*log2)(double x);                    // the build's lane log2, on one argument (tests)
    double (*log2Quotient)(double x, double y);  // its log2 |x / y| (tests)
    bool (*runsHere)();
};

// The builds in this binary, widest first (the baseline one always, last).
std::span<const FmiKernel> fmiKernels();
// The widest one this CPU runs.
const FmiKernel& fmiKernel();

// The entry points (three per translation unit).
double fmiRowSumV4(const int* const*, const int* const*, const int* const*, int, int, const double*);
double fmiRowSumV3(const int* const*, const int* const*, const int* const*, int, int, const double*);
double fmiRowSumBase(const int* const*, const int* const*, const int* const*, int, int, const double*);
double fmiLog2V4(double), fmiLog2V3(double), fmiLog2Base(double);
double fmiLog2QuotientV4(double, double), fmiLog2QuotientV3(double, double),
    fmiLog2QuotientBase(double, double);

}  // namespace hotgauge::fusion::detail
