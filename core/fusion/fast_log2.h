// Internal to core/fusion: FMI's lane vectors (GCC vector extensions, HOTGAUGE_FMI_LANES doubles:
// 8 unless the including file says otherwise) and a branch-free, table-free log2 on them, for the
// per-cell entropies of FMI. Each of FMI's kernel builds (core/fusion/fmi_kernel.inc) names its
// own namespace HOTGAUGE_FMI_ISA, so builds for different instruction sets and lane counts never
// share an inline function.
#pragma once

#include <cstdint>

// The lane types are only ever passed between always-inline functions of one translation unit,
// so the note that their by-value ABI differs between targets does not apply (it would be
// printed for every helper of the narrower builds).
#pragma GCC diagnostic ignored "-Wpsabi"

#ifndef HOTGAUGE_FMI_LANES
#define HOTGAUGE_FMI_LANES 8
#endif
#ifndef HOTGAUGE_FMI_ISA
#define HOTGAUGE_FMI_ISA generic
#endif

namespace hotgauge::fusion::detail {
inline namespace HOTGAUGE_FMI_ISA {

// The lanes of one vector: a whole register of the instruction set the file is built for (8 for
// AVX-512, 4 for AVX2, 2 for SSE2); GCC splits wider vectors, and for 8 lanes on AVX2 it lowered
// the selects to scalar compares.
inline constexpr int kLanes = HOTGAUGE_FMI_LANES;
typedef double VecD __attribute__((vector_size(8 * kLanes)));
typedef std::int64_t VecI __attribute__((vector_size(8 * kLanes)));  // lane masks: -1 true, 0 false

[[gnu::always_inline]] inline VecD splat(double x) { return VecD{} + x; }

// log2 of each lane, for positive normal arguments (other lanes give garbage, no trap; callers
// select them away). x = 2^e m with m in [sqrt(1/2), sqrt(2)); s = (m - 1) / (m + 1), |s| <=
// 3 - 2 sqrt(2) = 0.1716; ln m = 2 atanh s = 2 (s + s^3/3 + ... + s^19/19), the first omitted
// term 2 s^21 / 21 < 1e-17 (Abramowitz & Stegun 4.5.64's series for atanh). m - 1 is exact
// (Sterbenz), m + 1 and the quotient round once each (2.2e-16 relative on s, so ~8e-17 on ln m),
// the series and the final e + ln m / ln 2 round to the result's ulp: |vlog2(x) - log2(x)| <
// 4e-16 + 2.5e-16 |log2 x| (checked against std::log2 on random arguments in
// tests/core/test_fusion_metrics.cpp).
[[gnu::always_inline]] inline VecD vlog2(const VecD& x) {
    const VecI bits = __builtin_bit_cast(VecI, x);
    VecI e = ((bits >> 52) & 0x7ff) - 1023;
    const VecI mantissa = (bits & 0x000fffffffffffffLL) | 0x3ff0000000000000LL;
    VecD m = __builtin_bit_cast(VecD, mantissa);  // [1, 2)
    const VecI big = m > splat(1.41421356237309504880);
    m = big ? m * 0.5 : m;
    e -= big;  // true is -1
    // e to double without an int64 conversion instruction (AVX2 has none): 1.5 * 2^52 + e has
    // e in its low mantissa bits for |e| < 2^51.
    const VecI eBits = e + 0x4338000000000000LL;
    const VecD ed = __builtin_bit_cast(VecD, eBits) - 6755399441055744.0;
    const VecD s = (m - 1.0) / (m + 1.0);
    const VecD s2 = s * s;
    // Estrin's scheme in s^2: a dependency chain of depth 4 instead of Horner's 10 (FMI takes
    // 34 of these per 8 window positions; same error bound, checked by the same test).
    const VecD s4 = s2 * s2, s8 = s4 * s4;
    const VecD q0 = 1.0 + s2 * (1.0 / 3.0), q1 = 1.0 / 5.0 + s2 * (1.0 / 7.0), q2 = 1.0 / 9.0 + s2 * (1.0 / 11.0),
               q3 = 1.0 / 13.0 + s2 * (1.0 / 15.0), q4 = 1.0 / 17.0 + s2 * (1.0 / 19.0);
    const VecD r0 = q0 + s4 * q1, r1 = q2 + s4 * q3;
    const VecD p = (r0 + s8 * r1) + (s8 * s8) * q4;
    constexpr double k2InvLn2 = 2.8853900817779268147;  // 2 / ln 2
    return ed + (s * k2InvLn2) * p;
}

// One argument through the lane code (tests).
inline double fastLog2(double x) {
    const VecD v = vlog2(splat(x));
    return v[0];
}

}  // namespace HOTGAUGE_FMI_ISA
}  // namespace hotgauge::fusion::detail
