// Fusion metrics. FMI follows the definition of Haghighat & Razian's Fast-FMI (window PDFs
// from min-max normalised features, CDFs, Nelsen's simplified joint PDF between the independent
// and the Frechet bound distribution); the sums are reorganised so each window needs only the
// logarithms of the cells where the Frechet bound has mass (a staircase of <= 2l - 1 cells),
// and are evaluated for 8 windows at once without a branch (docs/fusion.md, "How FMI is computed").
#include "core/fusion/metrics.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "core/fusion/fast_log2.h"
#include "core/fusion/simd_clones.h"

namespace hotgauge::fusion {

namespace {

constexpr int kMaxWindow = 7;
constexpr int kMaxFeature = 1020;  // gradient features doubled: 0 .. 2 * 510
constexpr int kLutSize = kMaxWindow * kMaxWindow * kMaxFeature + 1;

using detail::kLanes;
using detail::splat;
using detail::VecD;
using detail::VecI;

// log2 of the integers 0 .. kLutSize-1 (entry 0 unused): a window's PDF entries are d / D
// with integer d and D, so the marginal entropies need no logarithm of their own.
const std::vector<double>& log2Table() {
    static const std::vector<double> table = [] {
        std::vector<double> t(kLutSize, 0.0);
        for (int i = 1; i < kLutSize; ++i) t[static_cast<size_t>(i)] = std::log2(static_cast<double>(i));
        return t;
    }();
    return table;
}

[[gnu::always_inline]] inline VecD vmin(const VecD& a, const VecD& b) { return a < b ? a : b; }
[[gnu::always_inline]] inline VecD vmax(const VecD& a, const VecD& b) { return a > b ? a : b; }
[[gnu::always_inline]] inline VecD vabs(const VecD& a) { return a < 0.0 ? -a : a; }

// Table entries at integer lanes (GCC has no portable gather; 8 scalar loads).
typedef std::int32_t VecI32 __attribute__((vector_size(4 * kLanes)));
[[gnu::always_inline]] inline VecD lookup(const double* t, const VecI32& idx) {
    VecD r;
    for (int i = 0; i < kLanes; ++i) r[i] = t[idx[i]];
    return r;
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
    VecI32 x[L];       // the raw feature values (window equality)
    VecD d[L];
    VecD cdf[L + 1];   // cdf[0] = 0, cdf[i] = d_1 + ... + d_i
    VecD D, entropy;   // entropy in bits
    VecD sumCdf;       // cdf[1] + ... + cdf[L]
    VecD centredSq;    // sum (L d_i - D)^2: L^2 D^2 times the PDF's squared deviation from 1/L
    VecD var;          // D^2 times the variance of the index under the PDF (MATLAB's aSd^2)
};

template <int L>
[[gnu::always_inline]] inline void makePdf(const int* const* rows, int q0, const double* lg, PdfLanes<L>& w) {
    constexpr int window = L == 1 ? 1 : L == 9 ? 3 : L == 25 ? 5 : 7;
    static_assert(window * window == L);
    // The normalisation in 32-bit integer lanes: the table indices need no conversion from
    // double (one per lane and entry before), and window equality is a bitwise test.
    VecI32* xi = w.x;
    int k = 0;
    for (int dc = 0; dc < window; ++dc)  // column-major, as MATLAB's sub(:)
        for (int dr = 0; dr < window; ++dr, ++k) std::memcpy(&xi[k], rows[dr] + q0 + dc, sizeof xi[k]);
    VecI32 mn = xi[0], mx = xi[0];
    for (int i = 1; i < L; ++i) mn = xi[i] < mn ? xi[i] : mn, mx = xi[i] > mx ? xi[i] : mx;
    const VecI32 flat = mn == mx;
    VecI32 Di = VecI32{} + 0;
    // Two partial sums each (even and odd entries), so the additions of one window need not wait
    // for each other (the integer sums do not depend on the order).
    VecD s1[2] = {splat(0.0), splat(0.0)}, s2[2] = {splat(0.0), splat(0.0)}, sq[2] = {splat(0.0), splat(0.0)},
         dlg[2] = {splat(0.0), splat(0.0)};
    w.cdf[0] = splat(0.0);
    for (int i = 0; i < L; ++i) {
        const VecI32 di = flat ? VecI32{} + 1 : xi[i] - mn;
        Di += di;
        const VecD d = __builtin_convertvector(di, VecD);
        w.d[i] = d;
        w.cdf[i + 1] = __builtin_convertvector(Di, VecD);
        s1[i % 2] += static_cast<double>(i + 1) * d;
        s2[i % 2] += static_cast<double>((i + 1) * (i + 1)) * d;
        sq[i % 2] += d * d;
        dlg[i % 2] += d * lookup(lg, di);  // 0 for d = 0
    }
    const VecD D = w.cdf[L], S1 = s1[0] + s1[1];
    w.D = D;
    // H = -sum (d/D) log2(d/D) = log2 D - sum d log2 d / D
    w.entropy = lookup(lg, Di) - (dlg[0] + dlg[1]) / D;
    w.sumCdf = static_cast<double>(L + 1) * D - S1;  // sum_i cdf_i = sum_i (L + 1 - i) d_i
    w.centredSq = static_cast<double>(L) * (static_cast<double>(L) * (sq[0] + sq[1]) - D * D);  // sum (L d_i - D)^2
    w.var = D * (s2[0] + s2[1]) - S1 * S1;  // exactly zero when only one entry carries mass
}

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
// the <= 2L - 1 elementary intervals of the merged partition of (0, T] by the two CDFs, one
// ending at each F_i and one at each S_j that is no F_i. The lower bound is the upper bound of F
// against the source reversed (G_k = T - S_{L-k}), so both cases share the code.
template <int L>
[[gnu::always_inline]] inline VecD windowFmi(const PdfLanes<L>& s, const PdfLanes<L>& f) {
    // Pearson correlation of the two PDFs (as vectors of L samples).
    // num = sum (L d_s - D_s)(L d_f - D_f) = L (L sum d_s d_f - D_s D_f), exact.
    VecD sd[2] = {splat(0.0), splat(0.0)};
    for (int i = 0; i < L; ++i) sd[i % 2] += s.d[i] * f.d[i];
    const VecD T = s.D * f.D;
    const VecD num = static_cast<double>(L) * (static_cast<double>(L) * (sd[0] + sd[1]) - T);
    const VecI upper = num >= 0.0;
    VecD F[L + 1], G[L + 1], dg[L];
    const VecD sumF = f.sumCdf * s.D, sumS = s.sumCdf * f.D;
    for (int i = 0; i <= L; ++i) {
        F[i] = f.cdf[i] * s.D;
        G[i] = upper ? s.cdf[i] * f.D : T - s.cdf[L - i] * f.D;
    }
    for (int j = 0; j < L; ++j) dg[j] = upper ? s.d[j] : s.d[L - 1 - j];
    // Sum of the bound over all cells (Hoeffding's covariance of the bound distribution):
    // upper: U = sum_ij min(F_i, G_j); lower: sum_ij max(F_i + S_j - T, 0) = (L + 1) sum F - U.
    // F_L = G_L = T, so the last row and column are sums of the other list.
    VecD U = sumF;
    for (int j = 1; j < L; ++j) U += G[j];
    // Four partial sums, so the L^2 additions need not wait for each other (exact integers: the
    // order does not matter).
    {
        VecD part[4] = {splat(0.0), splat(0.0), splat(0.0), splat(0.0)};
        int k = 0;
        for (int i = 1; i < L; ++i)
            for (int j = 1; j < L; ++j, ++k) part[k % 4] += vmin(F[i], G[j]);
        U += (part[0] + part[1]) + (part[2] + part[3]);
    }
    const VecD boundSum = upper ? U : static_cast<double>(L + 1) * sumF - U;
    const VecD invT = 1.0 / T;
    const VecD cov = boundSum * invT - sumF * invT * (sumS * invT);
    // mix = c / corrBound, c = num / sqrt(ss ff), corrBound = cov / (sd_f sd_s): one square root.
    // active: c != 0 and both index SDs non-zero (one comparison on a product of exact integers:
    // GCC 12 scalarises `==` masks combined with `&` in the AVX-512 clone).
    const VecI active = num * s.var * f.var != 0.0;
    const VecD sdRatio = vsqrt(active ? (f.var * s.var) / (f.D * f.D * s.D * s.D * s.centredSq * f.centredSq)
                                      : splat(1.0));
    const VecD mix = active ? num * sdRatio / cov : splat(0.0);
    const VecD keep = 1.0 - mix;
    const VecD g = keep != 0.0 ? keep : splat(1.0);
    // Sum over cells of (mix m + keep dd) log2|(mix m + keep dd) / (g dd)|, in four partial sums
    // (the cells are independent; one chain would serialise them).
    VecD part[4] = {splat(0.0), splat(0.0), splat(0.0), splat(0.0)};
    int cells = 0;
    auto cell = [&](const VecD& mass, const VecD& dd) {
        VecD& sum = part[cells++ % 4];
        const VecD x = mix * mass + keep * dd;
        const VecD ratio = x != 0.0 ? vabs(x / (g * dd)) : splat(1.0);  // x != 0: dd != 0 (mass > 0 needs both steps)
        sum += x * detail::vlog2(ratio);
    };
    // The sweeps below find, for each cell, the step of the other CDF that contains it: its start
    // and its d. Both go in one exact double, start * K + d (d < K = 1024; start K + d < 2^42), so one
    // comparison and one select per candidate step suffice: start < F_i iff start K + d < F_i K.
    constexpr double K = 1024.0;
    auto unpack = [](const VecD& p, VecD& start, VecD& d) {
        const VecD magic = splat(6755399441055744.0);  // 1.5 * 2^52: adding it rounds to an integer
        start = (p * (1.0 / K) - (K - 1.0) / (2.0 * K) + magic) - magic;  // d / K - 0.4995 rounds to 0
        d = p - K * start;
    };
    VecD PG[L], PF[L];
    for (int j = 0; j < L; ++j) PG[j] = G[j] * K + dg[j], PF[j] = F[j] * K + f.d[j];
    // Interval ending at F_i: (max(F_{i-1}, G_{j-1}), F_i] for the j with G_{j-1} < F_i <= G_j.
    for (int i = 1; i <= L; ++i) {
        const VecD FK = F[i] * K;
        VecD pk = PG[0];
        for (int j = 1; j < L; ++j) pk = PG[j] < FK ? PG[j] : pk;
        VecD gPrev, dgc;
        unpack(pk, gPrev, dgc);
        cell(F[i] - vmax(F[i - 1], gPrev), f.d[i - 1] * dgc);
    }
    // Interval ending at G_j, j < L (G_L = F_L = T), for the i with F_{i-1} < G_j <= F_i,
    // unless G_j = F_i (then it is the interval counted at F_i).
    for (int j = 1; j < L; ++j) {
        const VecD GK = G[j] * K;
        VecD pk = PF[0];
        for (int i = 1; i < L; ++i) pk = PF[i] < GK ? PF[i] : pk;
        VecD fPrev, dfc;
        unpack(pk, fPrev, dfc);
        const VecI tie = G[j] == fPrev + dfc * s.D;
        cell(tie ? splat(0.0) : G[j] - vmax(G[j - 1], fPrev), dfc * dg[j - 1]);
    }
    const VecD mi = detail::vlog2(vabs(g)) + ((part[0] + part[1]) + (part[2] + part[3])) * invT;
    const VecD denom = s.entropy + f.entropy;
    const VecD v = mi * denom != 0.0 ? 2.0 * mi / denom : splat(0.0);  // |mi|, denom >> 1e-300
    VecI32 differ = s.x[0] ^ f.x[0];  // identical windows score 1
    for (int i = 1; i < L; ++i) differ |= s.x[i] ^ f.x[i];
    return __builtin_convertvector(differ, VecD) == 0.0 ? splat(1.0) : v;
}

// One row of the integer feature: pixels, or twice MATLAB's horizontal gradient (an exact
// integer; FMI's min-max normalisation makes the factor irrelevant). o has `cols` >= n entries:
// past n the last value is repeated, so a lane block of windows can always be loaded.
void featureRow(const std::uint8_t* p, int n, FmiFeature feature, int* o, int cols) {
    if (feature == FmiFeature::Pixels || n < 2) {
        for (int x = 0; x < n; ++x) o[x] = p[x];
        if (feature == FmiFeature::Gradient) o[0] = 0;
    } else {
        o[0] = 2 * (p[1] - p[0]);
        for (int x = 1; x + 1 < n; ++x) o[x] = p[x + 1] - p[x - 1];
        o[n - 1] = 2 * (p[n - 1] - p[n - 2]);
    }
    for (int x = n; x < cols; ++x) o[x] = o[n - 1];
}

// Exact integer sums of one row for corrDiff: x = f - s, y = o. Per row they fit in 32 bits
// (|x|, y <= 255, so |x y| and x^2 < 2^16, times <= 2^15 columns), which the vector units
// multiply directly; cloned for AVX-512 / AVX2.
struct CorrSums {
    std::int64_t x = 0, y = 0, xx = 0, yy = 0, xy = 0;
};

HOTGAUGE_SIMD_CLONES
void corrRow(const std::uint8_t* pf, const std::uint8_t* ps, const std::uint8_t* po, int n, CorrSums& out) {
    std::int32_t a = 0, b = 0, aa = 0, bb = 0, ab = 0;
    for (int c = 0; c < n; ++c) {
        const std::int32_t x = pf[c] - ps[c], y = po[c];
        a += x, b += y, aa += x * x, bb += y * y, ab += x * y;
    }
    out.x += a, out.y += b, out.xx += aa, out.yy += bb, out.xy += ab;
}

// Pearson correlation of x = f - s (the fused image minus one source) with y = o (the other
// source), from exact integer sums (8-bit inputs: every sum fits in 64 bits for any frame).
double corrDiff(const cv::Mat& f, const cv::Mat& s, const cv::Mat& o) {
    CV_Assert(f.cols < (1 << 15));  // the 32-bit row sums of corrRow
    CorrSums t;
    for (int r = 0; r < f.rows; ++r) corrRow(f.ptr<std::uint8_t>(r), s.ptr<std::uint8_t>(r), o.ptr<std::uint8_t>(r), f.cols, t);
    const std::int64_t sx = t.x, sy = t.y, sxx = t.xx, syy = t.yy, sxy = t.xy;
    const long double n = static_cast<long double>(f.total());
    const long double cxy = n * sxy - static_cast<long double>(sx) * sy;
    const long double cxx = n * sxx - static_cast<long double>(sx) * sx;
    const long double cyy = n * syy - static_cast<long double>(sy) * sy;
    return static_cast<double>(cxy / std::sqrt(cxx * cyy));  // 0/0 = NaN when one side is constant, as corr2
}

// AG's sum over one row: gx, gy as MATLAB's gradient; the two border columns apart, so the
// interior loop has no branch (it stays scalar: an in-order double sum; sqrt is inlined, the
// file is built with -fno-math-errno, core/CMakeLists.txt).
double agRow(const std::uint8_t* p, const std::uint8_t* up, const std::uint8_t* dn, double sy, int N) {
    auto term = [&](double gx, int c) {
        const double gy = sy * (dn[c] - up[c]);
        return std::sqrt(0.5 * (gx * gx + gy * gy));
    };
    double s = term(p[1] - p[0], 0);
    for (int c = 1; c + 1 < N; ++c) s += term(0.5 * (p[c + 1] - p[c - 1]), c);
    return s + term(p[N - 1] - p[N - 2], N - 1);
}

double pairMi(const cv::Mat& x, const cv::Mat& f) {
    std::vector<double> joint(256 * 256, 0.0);
    double hx[256] = {}, hf[256] = {};
    for (int r = 0; r < x.rows; ++r) {
        const std::uint8_t* px = x.ptr<std::uint8_t>(r);
        const std::uint8_t* pf = f.ptr<std::uint8_t>(r);
        for (int c = 0; c < x.cols; ++c) joint[static_cast<size_t>(px[c]) * 256 + pf[c]] += 1.0;
    }
    const double n = static_cast<double>(x.total());
    for (int i = 0; i < 256; ++i)
        for (int j = 0; j < 256; ++j) {
            const double v = joint[static_cast<size_t>(i) * 256 + j];
            hx[i] += v, hf[j] += v;
        }
    double mi = 0;
    for (int i = 0; i < 256; ++i)
        for (int j = 0; j < 256; ++j) {
            const double v = joint[static_cast<size_t>(i) * 256 + j];
            if (v > 0) mi += v / n * std::log2(v * n / (hx[i] * hf[j]));
        }
    return mi;
}

// Sum over the whole windows centred on row p of (FMI(A,F) + FMI(B,F)) / 2, kLanes windows at
// a time. Cloned for AVX-512 / AVX2: the lane code is written for 512-bit registers.
template <int L>
HOTGAUGE_SIMD_CLONES double fmiRow(const int* const* ra, const int* const* rb, const int* const* rf, int w, int N) {
    const double* lg = log2Table().data();
    PdfLanes<L> pa, pb, pf;
    const int count = N - 2 * w;  // window positions q = w .. N - w - 1; lane block starts at q0 - w
    double s = 0;
    for (int b0 = 0; b0 < count; b0 += kLanes) {
        // The last block is shifted back to stay inside the row and its repeated lanes skipped;
        // rows of fewer than kLanes windows are padded (featureRow) and the padding skipped.
        const int start = std::max(0, std::min(b0, count - kLanes));
        const int end = std::min(kLanes, count - start);
        makePdf<L>(rf, start, lg, pf);
        makePdf<L>(ra, start, lg, pa);
        makePdf<L>(rb, start, lg, pb);
        const VecD v = 0.5 * (windowFmi<L>(pa, pf) + windowFmi<L>(pb, pf));
        for (int i = b0 - start; i < end; ++i) s += v[i];
    }
    return s;
}

// The feature rows of the window rows around one row (ra[dr]: row p - w + dr); N: the image's
// width (the rows are padded wider).
double fmiRowSum(const int* const* ra, const int* const* rb, const int* const* rf, int w, int N) {
    switch (w) {
        case 0: return fmiRow<1>(ra, rb, rf, w, N);
        case 1: return fmiRow<9>(ra, rb, rf, w, N);
        case 2: return fmiRow<25>(ra, rb, rf, w, N);
        default: return fmiRow<49>(ra, rb, rf, w, N);
    }
}

}  // namespace

double entropyBits(const cv::Mat& f) {
    CV_Assert(f.type() == CV_8UC1);
    double h[256] = {};
    for (int r = 0; r < f.rows; ++r) {
        const std::uint8_t* p = f.ptr<std::uint8_t>(r);
        for (int c = 0; c < f.cols; ++c) h[p[c]] += 1.0;
    }
    const double n = static_cast<double>(f.total());
    double e = 0;
    for (double v : h)
        if (v > 0) e -= v / n * std::log2(v / n);
    return e;
}

double standardDeviation(const cv::Mat& f) {
    CV_Assert(f.type() == CV_8UC1);
    double s = 0, s2 = 0;
    for (int r = 0; r < f.rows; ++r) {
        const std::uint8_t* p = f.ptr<std::uint8_t>(r);
        std::int64_t a = 0, a2 = 0;
        for (int c = 0; c < f.cols; ++c) a += p[c], a2 += p[c] * p[c];
        s += static_cast<double>(a), s2 += static_cast<double>(a2);
    }
    const double n = static_cast<double>(f.total());
    const double mean = s / n;
    return std::sqrt(std::max(0.0, s2 / n - mean * mean));
}

double spatialFrequency(const cv::Mat& f) {
    CV_Assert(f.type() == CV_8UC1 && f.rows >= 2 && f.cols >= 2);
    std::int64_t rf = 0, cf = 0;
    for (int r = 0; r < f.rows; ++r) {
        const std::uint8_t* p = f.ptr<std::uint8_t>(r);
        std::int64_t a = 0, b = 0;
        for (int c = 1; c < f.cols; ++c) {
            const int d = p[c] - p[c - 1];
            a += d * d;
        }
        if (r > 0) {
            const std::uint8_t* q = f.ptr<std::uint8_t>(r - 1);
            for (int c = 0; c < f.cols; ++c) {
                const int d = p[c] - q[c];
                b += d * d;
            }
        }
        rf += a, cf += b;
    }
    const double M = f.rows, N = f.cols;
    return std::sqrt(static_cast<double>(rf) / (M * (N - 1)) + static_cast<double>(cf) / ((M - 1) * N));
}

double averageGradient(const cv::Mat& f) {
    CV_Assert(f.type() == CV_8UC1 && f.rows >= 2 && f.cols >= 2);
    const int M = f.rows, N = f.cols;
    std::vector<double> rowSum(static_cast<size_t>(M), 0.0);
    cv::parallel_for_(cv::Range(0, M), [&](const cv::Range& range) {
        for (int r = range.start; r < range.end; ++r) {
            const std::uint8_t* p = f.ptr<std::uint8_t>(r);
            const std::uint8_t* up = f.ptr<std::uint8_t>(r == 0 ? 0 : r - 1);
            const std::uint8_t* dn = f.ptr<std::uint8_t>(r == M - 1 ? M - 1 : r + 1);
            const double sy = (r == 0 || r == M - 1) ? 1.0 : 0.5;  // one-sided at the borders
            rowSum[static_cast<size_t>(r)] = agRow(p, up, dn, sy, N);
        }
    });
    double s = 0;
    for (double v : rowSum) s += v;
    return s / (static_cast<double>(M - 1) * static_cast<double>(N - 1));
}

double mutualInformation(const cv::Mat& a, const cv::Mat& b, const cv::Mat& f) {
    CV_Assert(a.type() == CV_8UC1 && b.type() == CV_8UC1 && f.type() == CV_8UC1);
    return pairMi(a, f) + pairMi(b, f);
}

double featureMutualInformation(const cv::Mat& a, const cv::Mat& b, const cv::Mat& f, FmiFeature feature,
                                int window) {
    CV_Assert(a.type() == CV_8UC1 && b.type() == CV_8UC1 && f.type() == CV_8UC1);
    CV_Assert(window % 2 == 1 && window >= 1 && window <= kMaxWindow);
    const int w = window / 2;
    const int M = a.rows, N = a.cols;
    if (M < window || N < window) return 0.0;
    const int cols = std::max(N, kLanes + 2 * w);
    (void)log2Table();  // built once, before the workers read it
    std::vector<double> rowSum(static_cast<size_t>(M - 2 * w), 0.0);
    // Stripes of rows; each keeps the feature rows of its current window rows in a small ring
    // (whole feature images were 3 x 16 MB at 2.7K, and their page faults cost ~20 % of FMI).
    constexpr int kStripes = 16;
    cv::parallel_for_(cv::Range(0, kStripes), [&](const cv::Range& range) {
        std::vector<int> ring(static_cast<size_t>(3 * window * cols));
        const cv::Mat* src[3] = {&a, &b, &f};
        auto slot = [&](int image, int y) { return ring.data() + (static_cast<size_t>(image) * window + y % window) * cols; };
        for (int stripe = range.start; stripe < range.end; ++stripe) {
            const int p0 = w + (M - 2 * w) * stripe / kStripes, p1 = w + (M - 2 * w) * (stripe + 1) / kStripes;
            for (int p = p0; p < p1; ++p) {
                for (int y = p == p0 ? p - w : p + w; y <= p + w; ++y)
                    for (int image = 0; image < 3; ++image)
                        featureRow(src[image]->ptr<std::uint8_t>(y), N, feature, slot(image, y), cols);
                const int* rows[3][kMaxWindow];
                for (int image = 0; image < 3; ++image)
                    for (int dr = 0; dr < window; ++dr) rows[image][dr] = slot(image, p - w + dr);
                rowSum[static_cast<size_t>(p - w)] = fmiRowSum(rows[0], rows[1], rows[2], w, N);
            }
        }
    });
    double s = 0;
    for (double v : rowSum) s += v;
    return s / (static_cast<double>(M - 2 * w) * static_cast<double>(N - 2 * w));
}

double sumOfCorrelationDifferences(const cv::Mat& a, const cv::Mat& b, const cv::Mat& f) {
    CV_Assert(a.type() == CV_8UC1 && b.type() == CV_8UC1 && f.type() == CV_8UC1);
    return corrDiff(f, b, a) + corrDiff(f, a, b);
}

std::string fusionMetrics(const cv::Mat& a, const cv::Mat& b, const cv::Mat& f, FusionMetrics& out,
                          FmiFeature feature) {
    for (const cv::Mat* m : {&a, &b, &f})
        if (m->type() != CV_8UC1) return "metrics need 8-bit single-channel images";
    if (a.size() != b.size() || a.size() != f.size()) return "metrics need three images of the same size";
    if (a.rows < 3 || a.cols < 3) return "metrics need images of at least 3x3 pixels";
    out.en = entropyBits(f);
    out.sd = standardDeviation(f);
    out.sf = spatialFrequency(f);
    out.ag = averageGradient(f);
    out.mi = mutualInformation(a, b, f);
    out.fmi = featureMutualInformation(a, b, f, feature, 3);
    out.scd = sumOfCorrelationDifferences(a, b, f);
    return {};
}

void toMetricImage(const cv::Mat& image, cv::Mat& out8) {
    if (image.type() == CV_8UC1) {
        out8 = image;
        return;
    }
    image.convertTo(out8, CV_8U);  // rounds to nearest and saturates
}

}  // namespace hotgauge::fusion
