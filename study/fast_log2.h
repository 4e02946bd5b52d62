// Internal to core/fusion: FMI's lane vectors (GCC vector extensions, HOTGAUGE_FMI_LANES doubles:
// 8 unless the including file says otherwise) and a branch-free log2 on them, for the per-cell
// entropies of FMI. Each of FMI's kernel builds (study/fmi_kernel.inc) names its own
// namespace HOTGAUGE_FMI_ISA, so builds for different instruction sets and lane counts never
// share an inline function.
#pragma once

#include <cstdint>

#ifndef HOTGAUGE_FMI_LANES
#define HOTGAUGE_FMI_LANES 8
#endif
#ifndef HOTGAUGE_FMI_ISA
#define HOTGAUGE_FMI_ISA generic
#endif
// The AVX-512 build's logarithm uses its exponent, mantissa and two-register permute
// instructions (below); the others use only arithmetic and bit operations.
#if HOTGAUGE_FMI_LANES == 8 && defined(__AVX512F__)
#define HOTGAUGE_FMI_AVX512 1
#include <immintrin.h>
#else
#define HOTGAUGE_FMI_AVX512 0
#endif

// The lane types are only ever passed between always-inline functions of one translation unit,
// so the note that their by-value ABI differs between targets does not apply (it would be
// printed for every helper of the narrower builds).
#pragma GCC diagnostic ignored "-Wpsabi"

namespace hotgauge::fusion::detail {
inline namespace HOTGAUGE_FMI_ISA {

// The lanes of one vector: a whole register of the instruction set the file is built for (8 for
// AVX-512, 4 for AVX2, 2 for SSE2); GCC splits wider vectors, and for 8 lanes on AVX2 it lowered
// the selects to scalar compares.
inline constexpr int kLanes = HOTGAUGE_FMI_LANES;
typedef double VecD __attribute__((vector_size(8 * kLanes)));
typedef std::int64_t VecI __attribute__((vector_size(8 * kLanes)));  // lane masks: -1 true, 0 false

[[gnu::always_inline]] inline VecD splat(double x) { return VecD{} + x; }
[[gnu::always_inline]] inline VecD vabs(const VecD& a) { return a < 0.0 ? -a : a; }

// Every build's log2 meets |vlog2(x) - log2(x)| < 4e-16 + 2.5e-16 |log2 x| for positive normal
// x, and vlog2Quotient(x, y) (log2 |x / y|) 6e-16 + 2.5e-16 |log2 |x / y||; other lanes give
// garbage, never a trap, and callers select them away. Both are checked against the C library
// for each build (tests/core/test_fusion_metrics.cpp, through fmi_kernel.h).
#if HOTGAUGE_FMI_AVX512

// x = 2^e m, m in [1, 2) (VGETEXPPD, VGETMANTPD); the top 4 bits of m's fraction pick one of 16
// cells of width 1/16, held in two registers and looked up by VPERMT2PD: c the cell's centre,
// inv = RN(1 / c), lc = log2(1 / inv) correctly rounded (GCC folds __builtin_log2 with MPFR).
// Then log2 x = e + lc + log2(1 + r), r = m inv - 1 in one FMA, |r| <= 1/33 (a rounding of
// 2^-53 |r|), and log2(1 + r) = r p(r), p the degree-7 minimax polynomial of log2(1 + r) / r on
// |r| <= 1/33 (Remez exchange in 60-digit decimals: study/log2_minimax.py), whose error
// there is 8.9e-16 on p, 2.7e-17 on r p (the series to r^10 would take three more operations
// per logarithm for 7e-18). The errors: lc's rounding <= 5.6e-17, the polynomial's 2.7e-17, its
// evaluation ~2e-17, lc + r p rounds at its own scale (< 1), adding e last half an ulp of the
// result. No division: the atanh form below needs one per logarithm, and a 512-bit division has
// the throughput of ~12 FMAs on this machine's AMD EPYC.
namespace log2cells {
constexpr double centre(int k) { return 1.0 + (k + 0.5) / 16.0; }
constexpr double inv(int k) { return 1.0 / centre(k); }
constexpr double lc(int k) { return -__builtin_log2(inv(k)); }
// p(r) = p0 + p1 r + ... + p7 r^7 (study/log2_minimax.py prints them).
constexpr double p0 = 1.4426950408889625, p1 = -0.7213475204444753, p2 = 0.48089834699406747,
                 p3 = -0.3606737602991548, p4 = 0.2885388389784904, p5 = -0.2404489146091889,
                 p6 = 0.20639400062514848, p7 = -0.18066845063374984;
}  // namespace log2cells

[[gnu::always_inline]] inline VecD vlog2(const VecD& x) {
    using namespace log2cells;
    const __m512d m = _mm512_maskz_getmant_pd(0xff, x, _MM_MANT_NORM_1_2, _MM_MANT_SIGN_zero);
    const VecD e = _mm512_maskz_getexp_pd(0xff, x);
    // VPERMT2PD reads the low 4 bits of each index: the fraction's top 4 bits after this shift.
    const __m512i cell = _mm512_maskz_srli_epi64(0xff, _mm512_castpd_si512(m), 48);
    const __m512d invLo = _mm512_setr_pd(inv(0), inv(1), inv(2), inv(3), inv(4), inv(5), inv(6), inv(7));
    const __m512d invHi =
        _mm512_setr_pd(inv(8), inv(9), inv(10), inv(11), inv(12), inv(13), inv(14), inv(15));
    const __m512d lcLo = _mm512_setr_pd(lc(0), lc(1), lc(2), lc(3), lc(4), lc(5), lc(6), lc(7));
    const __m512d lcHi = _mm512_setr_pd(lc(8), lc(9), lc(10), lc(11), lc(12), lc(13), lc(14), lc(15));
    const VecD r = _mm512_fmsub_pd(m, _mm512_permutex2var_pd(invLo, cell, invHi), _mm512_set1_pd(1.0));
    const VecD lcell = _mm512_permutex2var_pd(lcLo, cell, lcHi);
    // Estrin's scheme: a dependency chain of depth 3 instead of Horner's 7.
    const VecD r2 = r * r, r4 = r2 * r2;
    const VecD q01 = p0 + r * p1, q23 = p2 + r * p3, q45 = p4 + r * p5, q67 = p6 + r * p7;
    const VecD p = (q01 + r2 * q23) + r4 * (q45 + r2 * q67);
    return e + (lcell + r * p);  // e last: one rounding at the result's scale
}

// log2 |x / y| without a division: r0 = 1/y to 14 bits (VRCP14PD, relative error < 2^-14),
// q = x r0 (one rounding: 1.6e-16 on the logarithm), y r0 = 1 + eps exactly in one FMA, and
// log2 |x / y| = log2 |q| - log2(1 + eps), the latter (eps - eps^2/2 + eps^3/3) / ln 2 to 2e-18.
[[gnu::always_inline]] inline VecD vlog2Quotient(const VecD& x, const VecD& y) {
    const VecD r0 = _mm512_maskz_rcp14_pd(0xff, y);
    const VecD eps = y * r0 - 1.0;
    constexpr double k = 1.44269504088896340736;  // 1 / ln 2
    return vlog2(x * r0) - eps * (k + eps * (-0.5 * k + eps * (k / 3.0)));
}

#else

// x = 2^e m with m in [sqrt(1/2), sqrt(2)); s = (m - 1) / (m + 1), |s| <= 3 - 2 sqrt(2) =
// 0.1716; ln m = 2 atanh s = 2 (s + s^3/3 + ... + s^19/19), the first omitted term 2 s^21 / 21
// < 1e-17 (Abramowitz & Stegun 4.5.64's series for atanh). m - 1 is exact (Sterbenz), m + 1 and
// the quotient round once each (2.2e-16 relative on s, so ~8e-17 on ln m), the series and the
// final e + ln m / ln 2 round to the result's ulp. Only arithmetic and bit operations, for every
// instruction set.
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
    // Estrin's scheme in s^2: a dependency chain of depth 4 instead of Horner's 10.
    const VecD s4 = s2 * s2, s8 = s4 * s4;
    const VecD q0 = 1.0 + s2 * (1.0 / 3.0), q1 = 1.0 / 5.0 + s2 * (1.0 / 7.0),
               q2 = 1.0 / 9.0 + s2 * (1.0 / 11.0), q3 = 1.0 / 13.0 + s2 * (1.0 / 15.0),
               q4 = 1.0 / 17.0 + s2 * (1.0 / 19.0);
    const VecD r0 = q0 + s4 * q1, r1 = q2 + s4 * q3;
    const VecD p = (r0 + s8 * r1) + (s8 * s8) * q4;
    constexpr double k2InvLn2 = 2.8853900817779268147;  // 2 / ln 2
    return ed + (s * k2InvLn2) * p;
}

// log2 |x / y|: the quotient rounds once (1.6e-16 on the logarithm).
[[gnu::always_inline]] inline VecD vlog2Quotient(const VecD& x, const VecD& y) { return vlog2(vabs(x / y)); }

#endif

}  // namespace HOTGAUGE_FMI_ISA
}  // namespace hotgauge::fusion::detail
