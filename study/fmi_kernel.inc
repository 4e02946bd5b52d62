// FMI's window kernel (docs/fusion.md, "How FMI is computed"), the body of one translation unit
// per instruction set: study/fmi_kernel_{v4,v3,base}.cpp define HOTGAUGE_FMI_LANES (the
// doubles per lane vector: 8 = one AVX-512 register, 4 = one AVX2 register, 2 = SSE2),
// HOTGAUGE_FMI_ISA (the namespace of the lane helpers, so the three builds never share an
// inline function) and HOTGAUGE_FMI_SUFFIX (V4, V3, Base: the entry points' names in
// fmi_kernel.h), and include this file. Written for whole native registers: GCC 12 lowered
// 8-lane selects to scalar compares on AVX2 and SSE2, ~10x slower.
// Nothing from the standard library is instantiated here (the linker could keep this file's
// AVX-512 copy of a shared template for everyone).
#include <cstdint>
#if defined(__AVX2__)
#include <immintrin.h>  // the gathers
#endif

#include "study/fast_log2.h"
#include "study/fmi_kernel.h"

namespace hotgauge::fusion::detail {

namespace {

using HOTGAUGE_FMI_ISA::kLanes;
using HOTGAUGE_FMI_ISA::splat;
using HOTGAUGE_FMI_ISA::vabs;
using HOTGAUGE_FMI_ISA::VecD;
using HOTGAUGE_FMI_ISA::VecI;
namespace lanes = HOTGAUGE_FMI_ISA;

[[gnu::always_inline]] inline int imin(int a, int b) { return a < b ? a : b; }
[[gnu::always_inline]] inline int imax(int a, int b) { return a > b ? a : b; }

[[gnu::always_inline]] inline VecD vmin(const VecD& a, const VecD& b) { return a < b ? a : b; }
[[gnu::always_inline]] inline VecD vmax(const VecD& a, const VecD& b) { return a > b ? a : b; }

// Table entries at integer lanes: one gather instruction on AVX-512 and AVX2 (cheaper than kLanes
// scalar loads there), scalar loads elsewhere (GCC has no portable gather).
typedef std::int32_t VecI32 __attribute__((vector_size(4 * kLanes)));
[[gnu::always_inline]] inline VecD lookup(const double* t, const VecI32& idx) {
#if HOTGAUGE_FMI_AVX512
    return _mm512_mask_i32gather_pd(_mm512_setzero_pd(), 0xff, __m256i(idx), t, 8);
#elif HOTGAUGE_FMI_LANES == 4 && defined(__AVX2__)
    return _mm256_mask_i32gather_pd(_mm256_setzero_pd(), t, __m128i(idx),
                                    _mm256_castsi256_pd(_mm256_set1_epi64x(-1)), 8);
#else
    VecD r;
    for (int i = 0; i < kLanes; ++i) r[i] = t[idx[i]];
    return r;
#endif
}

// Integer lanes to double: GCC 12 splits the AVX-512 conversion of 8 int32 into two halves.
[[gnu::always_inline]] inline VecD toDouble(const VecI32& v) {
#if HOTGAUGE_FMI_AVX512
    return _mm512_maskz_cvtepi32_pd(0xff, __m256i(v));
#else
    return __builtin_convertvector(v, VecD);
#endif
}

[[gnu::always_inline]] inline VecD vsqrt(const VecD& x) {  // lanes >= 0 by construction
    VecD r;
    for (int i = 0; i < kLanes; ++i) r[i] = __builtin_sqrt(x[i]);
    return r;
}

// One window of one image's feature at kLanes consecutive positions, normalised: d_i = x_i - min
// (all 1 when constant), in MATLAB's column-major order, D = sum d. Every quantity is an exact
// integer in double (D <= 49 * 1020, D * s2 < 2^53).
template <int L>
struct PdfLanes {
    VecI32 x[L];  // the raw feature values (window equality)
    VecD d[L];
    VecD cdf[L + 1];  // cdf[0] = 0, cdf[i] = d_1 + ... + d_i
    VecD D, entropy;  // entropy in bits
    VecD sumCdf;      // cdf[1] + ... + cdf[L]
    VecD iCdf;        // 1 cdf[1] + 2 cdf[2] + ... + (L - 1) cdf[L - 1]
    VecD centredSq;   // sum (L d_i - D)^2: L^2 D^2 times the PDF's squared deviation from 1/L
    VecD var;         // D^2 times the variance of the index under the PDF (MATLAB's aSd^2)
};

#if HOTGAUGE_FMI_AVX512
// lg[0 .. 31] in four registers, looked up at 8 lanes by two VPERMT2PD and a blend, for windows
// whose entries differ by less than 32: a gather of 8 doubles has the throughput of ~45 FMAs on
// this machine (8 % of FMI's time).
inline constexpr int kRegisterLog2 = 32;
struct RegisterLog2 {
    __m512d t0, t1, t2, t3;
    explicit RegisterLog2(const double* lg)
        : t0(_mm512_loadu_pd(lg)),
          t1(_mm512_loadu_pd(lg + 8)),
          t2(_mm512_loadu_pd(lg + 16)),
          t3(_mm512_loadu_pd(lg + 24)) {}
    [[gnu::always_inline]] VecD operator()(const VecI32& d) const {
        const __m512i i = _mm512_maskz_cvtepi32_epi64(0xff, __m256i(d));
        const __m512d lo = _mm512_permutex2var_pd(t0, i, t1), hi = _mm512_permutex2var_pd(t2, i, t3);
        return _mm512_mask_blend_pd(_mm512_test_epi64_mask(i, _mm512_set1_epi64(16)), lo, hi);
    }
};
#endif

// The window's PDF from its raw entries x (lane vectors of 32-bit integers), their minimum and
// the flat-window mask; log2d gives log2 of integer lanes (< 32 or any, see makePdf).
template <int L, class Log2>
[[gnu::always_inline]] inline void fillPdf(const VecI32& mn, const VecI32& flat, const double* lg,
                                           const Log2& log2d, PdfLanes<L>& w) {
    const VecI32* xi = w.x;
    VecI32 Di = VecI32{} + 0;
    // Two partial sums each (even and odd entries), so the additions of one window need not wait
    // for each other (the integer sums do not depend on the order).
    VecD s1[2] = {splat(0.0), splat(0.0)}, s2[2] = {splat(0.0), splat(0.0)}, sq[2] = {splat(0.0), splat(0.0)},
         dlg[2] = {splat(0.0), splat(0.0)};
    w.cdf[0] = splat(0.0);
    for (int i = 0; i < L; ++i) {
        const VecI32 di = flat ? VecI32{} + 1 : xi[i] - mn;
        Di += di;
        const VecD d = toDouble(di);
        w.d[i] = d;
        w.cdf[i + 1] = toDouble(Di);
        s1[i % 2] += static_cast<double>(i + 1) * d;
        s2[i % 2] += static_cast<double>((i + 1) * (i + 1)) * d;
        sq[i % 2] += d * d;
        dlg[i % 2] += d * log2d(di);  // 0 for d = 0
    }
    const VecD D = w.cdf[L], S1 = s1[0] + s1[1];
    w.D = D;
    // H = -sum (d/D) log2(d/D) = log2 D - sum d log2 d / D
    w.entropy = lookup(lg, Di) - (dlg[0] + dlg[1]) / D;
    w.sumCdf = static_cast<double>(L + 1) * D - S1;  // sum_i cdf_i = sum_i (L + 1 - i) d_i
    // sum_{i<L} i cdf_i = sum_m d_m (sum_{i=m}^{L-1} i) = L (L - 1) / 2 D - sum_m m (m - 1) d_m / 2
    w.iCdf = static_cast<double>(L * (L - 1) / 2) * D - 0.5 * ((s2[0] + s2[1]) - S1);
    w.centredSq =
        static_cast<double>(L) * (static_cast<double>(L) * (sq[0] + sq[1]) - D * D);  // sum (L d_i - D)^2
    w.var = D * (s2[0] + s2[1]) - S1 * S1;  // exactly zero when only one entry carries mass
}

template <int L>
[[gnu::always_inline]] inline void makePdf(const int* const* rows, int q0, const double* lg, PdfLanes<L>& w) {
    constexpr int window = L == 1 ? 1 : L == 9 ? 3 : L == 25 ? 5 : 7;
    static_assert(window * window == L);
    // The normalisation in 32-bit integer lanes: the table indices need no conversion from
    // double (which would cost one per lane and entry), and window equality is a bitwise test.
    VecI32* xi = w.x;
    int k = 0;
    for (int dc = 0; dc < window; ++dc)  // column-major, as MATLAB's sub(:)
        for (int dr = 0; dr < window; ++dr, ++k) __builtin_memcpy(&xi[k], rows[dr] + q0 + dc, sizeof xi[k]);
    VecI32 mn = xi[0], mx = xi[0];
    for (int i = 1; i < L; ++i) mn = xi[i] < mn ? xi[i] : mn, mx = xi[i] > mx ? xi[i] : mx;
    const VecI32 flat = mn == mx;
#if HOTGAUGE_FMI_AVX512
    // The entropy's log2 d from registers when every lane's entries differ by less than 32 (99 %
    // of the bench frame's window blocks: image noise spans a few grey levels), else gathered.
    if (_mm256_cmpgt_epi32_mask(__m256i(mx - mn), _mm256_set1_epi32(kRegisterLog2 - 1)) == 0) {
        const RegisterLog2 table(lg);
        return fillPdf<L>(mn, flat, lg, table, w);
    }
#endif
    fillPdf<L>(
        mn, flat, lg, [lg](const VecI32& d) { return lookup(lg, d); }, w);
}

// Batcher's odd-even merge (Knuth, TAOCP vol. 3, 5.3.4) as a fixed network of compare-exchanges
// on 2N wires: wires 0 .. N - 1 and N .. 2N - 1 each hold a sorted list; after the network, wire
// out[k] holds the k-th smallest of the 2N. Built at compile time for any N (the two halves of
// a recursion step need not have equal lengths) and proved there by the 0-1 principle.
template <int N>
struct MergeNetwork {
    static constexpr int kMax = 2 * N;
    struct Wires {
        int n = 0;
        int w[kMax] = {};
    };
    int count = 0;
    int lo[N * 16] = {}, hi[N * 16] = {};  // compare-exchange c: min to wire lo[c], max to hi[c]
    int out[kMax] = {};

    constexpr Wires merge(const Wires& a, const Wires& b) {
        if (a.n == 0) return b;
        if (b.n == 0) return a;
        Wires c;
        if (a.n == 1 && b.n == 1) {
            lo[count] = a.w[0], hi[count] = b.w[0], ++count;
            c.n = 2, c.w[0] = a.w[0], c.w[1] = b.w[0];
            return c;
        }
        Wires ae, ao, be, bo;  // the even and odd positions of each list
        for (int i = 0; i < a.n; ++i) (i % 2 ? ao : ae).w[(i % 2 ? ao : ae).n++] = a.w[i];
        for (int i = 0; i < b.n; ++i) (i % 2 ? bo : be).w[(i % 2 ? bo : be).n++] = b.w[i];
        const Wires v = merge(ae, be), w = merge(ao, bo);  // |v| - |w| is 0, 1 or 2
        c.w[c.n++] = v.w[0];
        int i = 0;
        for (; i < w.n && i + 1 < v.n; ++i) {
            lo[count] = w.w[i], hi[count] = v.w[i + 1], ++count;
            c.w[c.n++] = w.w[i], c.w[c.n++] = v.w[i + 1];
        }
        for (; i + 1 < v.n; ++i) c.w[c.n++] = v.w[i + 1];
        for (; i < w.n; ++i) c.w[c.n++] = w.w[i];
        return c;
    }
    constexpr MergeNetwork() {
        Wires a, b;
        for (int i = 0; i < N; ++i) a.w[a.n++] = i, b.w[b.n++] = N + i;
        const Wires c = merge(a, b);
        for (int k = 0; k < kMax; ++k) out[k] = c.w[k];
    }
    // The 0-1 principle: a comparator network merges all sorted pairs of lists if it merges
    // those of zeros and ones (N + 1 choices of ones in each list). All (N + 1)^2 of them at
    // once, one bit each: on 0-1 values a compare-exchange is AND (min) and OR (max).
    constexpr bool mergesEveryPair() const {
        constexpr int inputs = (N + 1) * (N + 1), words = (inputs + 63) / 64;
        std::uint64_t x[kMax][words] = {};
        for (int q = 0; q < inputs; ++q) {
            const int onesA = q / (N + 1), onesB = q % (N + 1);
            for (int i = 0; i < N; ++i) {
                if (i >= N - onesA) x[i][q / 64] |= std::uint64_t{1} << (q % 64);
                if (i >= N - onesB) x[N + i][q / 64] |= std::uint64_t{1} << (q % 64);
            }
        }
        for (int k = 0; k < count; ++k)
            for (int q = 0; q < words; ++q) {
                const std::uint64_t a = x[lo[k]][q], b = x[hi[k]][q];
                x[lo[k]][q] = a & b, x[hi[k]][q] = a | b;
            }
        for (int k = 1; k < kMax; ++k)  // sorted: no input has a 1 before a 0
            for (int q = 0; q < words; ++q)
                if (x[out[k - 1]][q] & ~x[out[k]][q]) return false;
        return count <= N * 16;
    }
};

// The step d of a CDF point travels in its key as d / 2K (d < K; boundCells), so a cell's
// d_i d_j comes in units of 1 / 4K^2 (exactly: powers of two).
inline constexpr double kPackK = 1024.0, kDdUnits = 4.0 * kPackK * kPackK;

// Normalised FMI of one window pair (source s, fused f) in every lane, without a branch or a
// data-dependent index. Nelsen's joint PDF is mix * bound + keep * q p (keep = 1 - mix), the
// bound being the Frechet upper bound min(F, S) for c >= 0, the lower bound max(F + S - 1, 0)
// for c < 0. Off the bound's cells the joint PDF is keep q_i p_j, so with g = keep (1 when keep
// is 0) MI = sum_cells pc log2(pc / (q p)) is
//     MI = log2|g| + sum over the bound's cells k of pc_k log2|pc_k / (g q_i p_j)|
// (the cells of each row i of the bound carry F_i - F_{i-1} in all, those of each column
// p_j's share, which turns the product part's sums into the marginal entropies, and they cancel
// against H_A + H_F). On the common integer scale of the CDFs (F_i = cdf_f * D_s, S_j = cdf_s * D_f,
// T = D_s D_f) a cell with bound mass m and steps d_i, d_j has pc = (mix m + keep d_i d_j) / T and
// q_i p_j = d_i d_j / T: only integers and one logarithm per cell. The bound has mass only on
// the 2L - 1 elementary intervals of the merged partition of (0, T] by the two CDFs' inner
// points F_1 .. F_{L-1} and G_1 .. G_{L-1} (an interval between equal points is empty and adds
// nothing). The lower bound is the upper bound of F against the source reversed (G_k = T -
// S_{L-k}), so both cases share the code.
// In two halves: boundCells (the cells, the mixing weight) and windowFmi (the cells' logarithms),
// so that fmiRow can run the other pair's first half while this pair's mixing weight waits for
// its divisions and square root, instead of waiting for them.
template <int L>
struct PairCells {
    VecD mass[2 * L - 1], dd[2 * L - 1];  // each cell's bound mass and d_i d_j
    VecD mix, keep, g, invT;
};

template <int L>
[[gnu::always_inline]] inline void boundCells(const PdfLanes<L>& s, const PdfLanes<L>& f, PairCells<L>& out) {
    constexpr int N = L - 1;  // inner points per CDF
    // Pearson correlation of the two PDFs (as vectors of L samples).
    // num = sum (L d_s - D_s)(L d_f - D_f) = L (L sum d_s d_f - D_s D_f), exact.
    VecD sd[2] = {splat(0.0), splat(0.0)};
    for (int i = 0; i < L; ++i) sd[i % 2] += s.d[i] * f.d[i];
    const VecD T = s.D * f.D;
    const VecD num = static_cast<double>(L) * (static_cast<double>(L) * (sd[0] + sd[1]) - T);
    const VecI upper = num >= 0.0;
    const VecD sumF = f.sumCdf * s.D, sumS = s.sumCdf * f.D;
    // The divisions and the square root that do not wait for the sweep, first.
    const VecD invT = 1.0 / T;
    const VecI active = num * s.var * f.var != 0.0;
    const VecD sdRatio =
        vsqrt(active ? (f.var * s.var) / (f.D * f.D * s.D * s.D * s.centredSq * f.centredSq) : splat(1.0));
    // The two CDFs' inner points merged in one sorted list by a fixed network, each point packed
    // with what the sweep below needs as one exact double: PG_j = G_j + d^G_{j+1} / 2K and PF_i =
    // F_i + 1/2 + d^F_{i+1} / 2K, with the d of the step the point starts (d < K = 1024; the
    // integer parts < 2^32, the fractions multiples of 2^-11). At a tie G's point comes first, and
    // equal points leave an empty interval between them.
    constexpr double K = kPackK, h = 0.5 / K;
    static constexpr MergeNetwork<N> net{};
    static_assert(net.mergesEveryPair());
    VecD wire[2 * N];
    for (int j = 1; j <= N; ++j)
        wire[j - 1] = upper ? s.cdf[j] * f.D + s.d[j] * h : (T + s.d[L - 1 - j] * h) - s.cdf[L - j] * f.D;
    for (int i = 1; i <= N; ++i) wire[N + i - 1] = f.cdf[i] * s.D + (f.d[i] * h + 0.5);
#pragma GCC unroll 1024
    for (int c = 0; c < net.count; ++c) {
        const VecD a = wire[net.lo[c]], b = wire[net.hi[c]];
        wire[net.lo[c]] = vmin(a, b), wire[net.hi[c]] = vmax(a, b);
    }
    // The sweep over the merged points: the interval ending at the k-th point lies in the
    // current step of each CDF, whose d is that packed in the last point of that CDF passed (the
    // d here in units of 1/2K, so dd in units of 1/4K^2, exactly); its bound mass is its length.
    // On the way, the bound's sum over all cells (for its correlation), U = sum_ij min(F_i, G_j),
    // i, j = 1 .. L: over the inner points each pair adds the earlier of its two in the merged
    // order, and the k-th point (from 0) has N - 1 - k + i of the other list after it when it is
    // its own list's i-th, so that part is sum_k (N - 1 - k) z_k + sum_i i F_i + sum_j j G_j; the
    // points T add the inner sums and T. Only the first term needs the merge.
    VecD* mass = out.mass;
    VecD* dd = out.dd;
    VecD U;
    {
        constexpr double n1 = N * (N + 1) / 2;  // 1 + 2 + ... + N
        // sum_j j G_j and sum_j G_j over the inner points; reversed: G_j = T - S_{L-j}, and
        // sum_j j S_{L-j} = sum_k (L - k) S_k.
        const VecD sumInnerS = sumS - T;
        const VecD iG = upper ? s.iCdf * f.D : n1 * T - (static_cast<double>(L) * sumInnerS - s.iCdf * f.D);
        const VecD sumInnerG = upper ? sumInnerS : static_cast<double>(N) * T - sumInnerS;
        const VecD ends = (f.iCdf * s.D + iG) + ((sumF - T) + sumInnerG + T);
        VecD prev = splat(0.0), dF = f.d[0] * h, dG = (upper ? s.d[0] : s.d[L - 1]) * h;
        VecD partU[2] = {ends, splat(0.0)};
#pragma GCC unroll 128
        for (int k = 0; k <= 2 * N; ++k) {
            VecD v = T, frac = splat(0.0);
            if (k < 2 * N) {
                const VecD p = wire[net.out[k]];
#if HOTGAUGE_FMI_AVX512
                v = _mm512_maskz_roundscale_pd(0xff, p, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC);
#else
                // floor: the fraction is a multiple of 2^-11 in [0, 1), so shifted by 1/2 - 2^-12
                // it rounds to the integer part (1.5 * 2^52 added rounds to an integer).
                const VecD magic = splat(6755399441055744.0);
                v = (p - (0.5 - 0.5 * h) + magic) - magic;
#endif
                frac = p - v;
                partU[k % 2] += static_cast<double>(N - 1 - k) * v;
            }
            mass[k] = v - prev;
            dd[k] = dF * dG;
            prev = v;
            if (k < 2 * N) {
                const VecI atF = frac >= 0.5;
                dF = atF ? frac - 0.5 : dF;
                dG = atF ? dG : frac;
            }
        }
        U = partU[0] + partU[1];
    }
    // lower bound: sum_ij max(F_i + S_j - T, 0) = (L + 1) sum F - U
    const VecD boundSum = upper ? U : static_cast<double>(L + 1) * sumF - U;
    const VecD cov = boundSum * invT - sumF * invT * (sumS * invT);
    // mix = c / corrBound, c = num / sqrt(ss ff), corrBound = cov / (sd_f sd_s): one square root.
    // active: c != 0 and both index SDs non-zero (one comparison on a product of exact integers:
    // GCC 12 scalarises `==` masks combined with `&` in the AVX-512 clone).
    const VecD mix = active ? num * sdRatio / cov : splat(0.0);
    out.mix = mix, out.keep = 1.0 - mix, out.g = out.keep != 0.0 ? out.keep : splat(1.0), out.invT = invT;
}

// The pair's normalised FMI from its cells (boundCells).
template <int L>
[[gnu::always_inline]] inline VecD windowFmi(const PdfLanes<L>& s, const PdfLanes<L>& f,
                                             const PairCells<L>& c) {
    constexpr int N = L - 1;
    const VecD* mass = c.mass;
    const VecD* dd = c.dd;
    // keep and g in dd's units (kDdUnits)
    const VecD mix = c.mix, keep = c.keep * kDdUnits, g = c.g, g4K2 = c.g * kDdUnits, invT = c.invT;
    // Sum over cells of (mix m + keep dd) log2|(mix m + keep dd) / (g dd)|, in four partial sums
    // (the cells are independent; one chain would serialise them).
    VecD part[4] = {splat(0.0), splat(0.0), splat(0.0), splat(0.0)};
#pragma GCC unroll 128
    for (int k = 0; k <= 2 * N; ++k) {
        const VecD x = mix * mass[k] + keep * dd[k];
        // x != 0 means dd != 0 (mass > 0 needs both steps); other lanes give garbage, not added.
        part[k % 4] = x != 0.0 ? part[k % 4] + x * lanes::vlog2Quotient(x, g4K2 * dd[k]) : part[k % 4];
    }
    const VecD mi = lanes::vlog2(vabs(g)) + ((part[0] + part[1]) + (part[2] + part[3])) * invT;
    const VecD denom = s.entropy + f.entropy;
    const VecD v = mi * denom != 0.0 ? 2.0 * mi / denom : splat(0.0);  // |mi|, denom >> 1e-300
    VecI32 differ = s.x[0] ^ f.x[0];                                   // identical windows score 1
    for (int i = 1; i < L; ++i) differ |= s.x[i] ^ f.x[i];
    return toDouble(differ) == 0.0 ? splat(1.0) : v;
}

// Sum over the whole windows centred on row p of (FMI(A,F) + FMI(B,F)) / 2, kLanes windows at
// a time.
template <int L>
double fmiRow(const int* const* ra, const int* const* rb, const int* const* rf, int w, int N,
              const double* lg) {
    PdfLanes<L> pa, pb, pf;
    const int count = N - 2 * w;  // window positions q = w .. N - w - 1; lane block starts at q0 - w
    double s = 0;
    for (int b0 = 0; b0 < count; b0 += kLanes) {
        // The last block is shifted back to stay inside the row and its repeated lanes skipped;
        // rows of fewer than kLanes windows are padded (featureRow) and the padding skipped.
        const int start = imax(0, imin(b0, count - kLanes));
        const int end = imin(kLanes, count - start);
        makePdf<L>(rf, start, lg, pf);
        makePdf<L>(ra, start, lg, pa);
        PairCells<L> ca, cb;  // (A, F)'s mixing weight is ready by the time its logarithms start
        boundCells<L>(pa, pf, ca);
        makePdf<L>(rb, start, lg, pb);
        boundCells<L>(pb, pf, cb);
        const VecD v = 0.5 * (windowFmi<L>(pa, pf, ca) + windowFmi<L>(pb, pf, cb));
        for (int i = b0 - start; i < end; ++i) s += v[i];
    }
    return s;
}

}  // namespace

#define HOTGAUGE_FMI_CAT2(a, b) a##b
#define HOTGAUGE_FMI_CAT(a, b) HOTGAUGE_FMI_CAT2(a, b)
#define HOTGAUGE_FMI_NAME(name) HOTGAUGE_FMI_CAT(name, HOTGAUGE_FMI_SUFFIX)

double HOTGAUGE_FMI_NAME(fmiLog2)(double x) { return lanes::vlog2(splat(x))[0]; }

double HOTGAUGE_FMI_NAME(fmiLog2Quotient)(double x, double y) {
    return lanes::vlog2Quotient(splat(x), splat(y))[0];
}

double HOTGAUGE_FMI_NAME(fmiRowSum)(const int* const* ra, const int* const* rb, const int* const* rf, int w,
                                    int N, const double* lg) {
    switch (w) {
        case 0:
            return fmiRow<1>(ra, rb, rf, w, N, lg);
        case 1:
            return fmiRow<9>(ra, rb, rf, w, N, lg);
        case 2:
            return fmiRow<25>(ra, rb, rf, w, N, lg);
        default:
            return fmiRow<49>(ra, rb, rf, w, N, lg);
    }
}

}  // namespace hotgauge::fusion::detail
