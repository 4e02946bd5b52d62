// Fusion metrics. FMI follows the definition of Haghighat & Razian's Fast-FMI (window PDFs
// from min-max normalised features, CDFs, Nelsen's simplified joint PDF between the independent
// and the Frechet bound distribution); the sums are reorganised so each window needs only the
// logarithms of the cells where the Frechet bound has mass (a staircase of <= 2l - 1 cells),
// and are evaluated a register of windows at a time without a branch, in the window kernel
// (study/fmi_kernel.inc, one build per instruction set, chosen here at run time;
// docs/fusion.md, "How FMI is computed"). This file makes the feature rows and sums the rows.
#include "study/metrics.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "core/fusion/simd_clones.h"
#include "study/fmi_kernel.h"

namespace hotgauge::fusion {

namespace {

constexpr int kMaxWindow = 7;
constexpr int kMaxFeature = 1020;  // gradient features doubled: 0 .. 2 * 510
constexpr int kLutSize = kMaxWindow * kMaxWindow * kMaxFeature + 1;

// The cheap metrics' sums over rows, in a fixed number of row stripes run side by side: each
// stripe's exact integer partial is kept apart and the caller adds them in stripe order, so no
// value depends on the thread count.
constexpr int kRowStripes = 8;
template <class Partial, class Fn>
std::vector<Partial> overRowStripes(int rows, const Fn& fn) {
    std::vector<Partial> parts(kRowStripes);
    cv::parallel_for_(cv::Range(0, kRowStripes), [&](const cv::Range& range) {
        for (int s = range.start; s < range.end; ++s)
            fn(rows * s / kRowStripes, rows * (s + 1) / kRowStripes, parts[static_cast<size_t>(s)]);
    });
    return parts;
}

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
    for (const CorrSums& part : overRowStripes<CorrSums>(f.rows, [&](int r0, int r1, CorrSums&sums) {
             for (int r = r0; r < r1; ++r)
                 corrRow(f.ptr<std::uint8_t>(r), s.ptr<std::uint8_t>(r), o.ptr<std::uint8_t>(r), f.cols,
                         sums);
         }))
        t.x += part.x, t.y += part.y, t.xx += part.xx, t.yy += part.yy, t.xy += part.xy;
    const std::int64_t sx = t.x, sy = t.y, sxx = t.xx, syy = t.yy, sxy = t.xy;
    const long double n = static_cast<long double>(f.total());
    const long double cxy = n * sxy - static_cast<long double>(sx) * sy;
    const long double cxx = n * sxx - static_cast<long double>(sx) * sx;
    const long double cyy = n * syy - static_cast<long double>(sy) * sy;
    return static_cast<double>(cxy / std::sqrt(cxx * cyy));  // 0/0 = NaN when one side is constant, as corr2
}

// AG's sum over one row: gx, gy as MATLAB's gradient; the two border columns apart, so the
// interior loop has no branch. Four partial sums, a column each in turn, in one vector, so
// four square roots are one instruction (sqrt is inlined: the file is built with
// -fno-math-errno, core/CMakeLists.txt); cloned for AVX-512 / AVX2.
HOTGAUGE_SIMD_CLONES
double agRow(const std::uint8_t* p, const std::uint8_t* up, const std::uint8_t* dn, double sy, int N) {
    auto term = [&](double gx, int c) {
        const double gy = sy * (dn[c] - up[c]);
        return std::sqrt(0.5 * (gx * gx + gy * gy));
    };
    typedef double Lanes __attribute__((vector_size(32)));
    Lanes part = {term(p[1] - p[0], 0), 0, 0, 0};
    int c = 1;
    for (; c + 4 < N; c += 4) {
        Lanes gx, gy, root;
        for (int k = 0; k < 4; ++k)
            gx[k] = 0.5 * (p[c + k + 1] - p[c + k - 1]), gy[k] = sy * (dn[c + k] - up[c + k]);
        const Lanes sq = 0.5 * (gx * gx + gy * gy);
        for (int k = 0; k < 4; ++k) root[k] = std::sqrt(sq[k]);
        part += root;
    }
    for (; c + 1 < N; ++c) part[0] += term(0.5 * (p[c + 1] - p[c - 1]), c);
    return ((part[0] + part[1]) + (part[2] + part[3])) + term(p[N - 1] - p[N - 2], N - 1);
}

// MI(x, f) from the 256 x 256 joint histogram. Counted in 32 bits into two tables, even and odd
// columns apart: flat image regions hit one bin over and over, and two tables halve that chain
// of dependent increments (the counts, and so the value, are the same).
double pairMi(const cv::Mat& x, const cv::Mat& f) {
    CV_Assert(x.total() < (std::size_t{1} << 32));
    std::vector<std::uint32_t> counts(2 * 256 * 256, 0);
    std::uint32_t* even = counts.data();
    std::uint32_t* odd = counts.data() + 256 * 256;
    for (int r = 0; r < x.rows; ++r) {
        const std::uint8_t* px = x.ptr<std::uint8_t>(r);
        const std::uint8_t* pf = f.ptr<std::uint8_t>(r);
        int c = 0;
        for (; c + 1 < x.cols; c += 2) {
            ++even[px[c] * 256 + pf[c]];
            ++odd[px[c + 1] * 256 + pf[c + 1]];
        }
        if (c < x.cols) ++even[px[c] * 256 + pf[c]];
    }
    auto joint = [&](int i, int j) { return static_cast<double>(even[i * 256 + j] + odd[i * 256 + j]); };
    double hx[256] = {}, hf[256] = {};
    for (int i = 0; i < 256; ++i)
        for (int j = 0; j < 256; ++j) {
            const double v = joint(i, j);
            hx[i] += v, hf[j] += v;
        }
    const double n = static_cast<double>(x.total());
    double mi = 0;
    for (int i = 0; i < 256; ++i)
        for (int j = 0; j < 256; ++j) {
            const double v = joint(i, j);
            if (v > 0) mi += v / n * std::log2(v * n / (hx[i] * hf[j]));
        }
    return mi;
}

}  // namespace

namespace detail {

std::span<const FmiKernel> fmiKernels() {
    static const FmiKernel kernels[] = {
#if HOTGAUGE_FMI_DISPATCH  // GCC on x86-64 (core/CMakeLists.txt): one build per instruction set
        {"x86-64-v4", 8, fmiRowSumV4, fmiLog2V4, fmiLog2QuotientV4,
         [] { return __builtin_cpu_supports("x86-64-v4") > 0; }},
        {"x86-64-v3", 4, fmiRowSumV3, fmiLog2V3, fmiLog2QuotientV3,
         [] { return __builtin_cpu_supports("x86-64-v3") > 0; }},
#endif
        {"baseline", 2, fmiRowSumBase, fmiLog2Base, fmiLog2QuotientBase, [] { return true; }},
    };
    return kernels;
}

const FmiKernel& fmiKernel() {
    static const FmiKernel& chosen = []() -> const FmiKernel& {
#if HOTGAUGE_FMI_DISPATCH
        __builtin_cpu_init();
#endif
        for (const FmiKernel& k : fmiKernels())
            if (k.runsHere()) return k;
        return fmiKernels().back();
    }();
    return chosen;
}

}  // namespace detail

double entropyBits(const cv::Mat& f) {
    CV_Assert(f.type() == CV_8UC1);
    CV_Assert(f.total() < (std::size_t{1} << 32));
    // Four tables of 32-bit counts, a column each in turn: consecutive equal pixels (flat
    // regions) would otherwise wait on each other's increment of one bin.
    struct Counts {
        std::uint32_t h[4][256] = {};
    };
    const std::vector<Counts> parts = overRowStripes<Counts>(f.rows, [&](int r0, int r1, Counts& t) {
        for (int r = r0; r < r1; ++r) {
            const std::uint8_t* p = f.ptr<std::uint8_t>(r);
            int c = 0;
            for (; c + 3 < f.cols; c += 4)
                ++t.h[0][p[c]], ++t.h[1][p[c + 1]], ++t.h[2][p[c + 2]], ++t.h[3][p[c + 3]];
            for (; c < f.cols; ++c) ++t.h[0][p[c]];
        }
    });
    const double n = static_cast<double>(f.total());
    double e = 0;
    for (int i = 0; i < 256; ++i) {
        std::uint32_t count = 0;
        for (const Counts& t : parts) count += t.h[0][i] + t.h[1][i] + t.h[2][i] + t.h[3][i];
        const double v = static_cast<double>(count);
        if (v > 0) e -= v / n * std::log2(v / n);
    }
    return e;
}

double standardDeviation(const cv::Mat& f) {
    CV_Assert(f.type() == CV_8UC1);
    struct Sums {
        std::int64_t a = 0, a2 = 0;
    };
    double s = 0, s2 = 0;  // exact: < 2^53 for any frame of fewer than 2^37 pixels
    for (const Sums& t : overRowStripes<Sums>(f.rows, [&](int r0, int r1, Sums&t) {
             for (int r = r0; r < r1; ++r) {
                 const std::uint8_t* p = f.ptr<std::uint8_t>(r);
                 std::int64_t a = 0, a2 = 0;
                 for (int c = 0; c < f.cols; ++c) a += p[c], a2 += p[c] * p[c];
                 t.a += a, t.a2 += a2;
             }
         }))
        s += static_cast<double>(t.a), s2 += static_cast<double>(t.a2);
    const double n = static_cast<double>(f.total());
    const double mean = s / n;
    return std::sqrt(std::max(0.0, s2 / n - mean * mean));
}

double spatialFrequency(const cv::Mat& f) {
    CV_Assert(f.type() == CV_8UC1 && f.rows >= 2 && f.cols >= 2);
    struct Sums {
        std::int64_t rf = 0, cf = 0;
    };
    std::int64_t rf = 0, cf = 0;
    for (const Sums& t : overRowStripes<Sums>(f.rows, [&](int r0, int r1, Sums&t) {
             for (int r = r0; r < r1; ++r) {
                 const std::uint8_t* p = f.ptr<std::uint8_t>(r);
                 std::int64_t a = 0, b = 0;
                 for (int c = 1; c < f.cols; ++c) {
                     const int d = p[c] - p[c - 1];
                     a += d * d;
                 }
                 if (r > 0) {  // each row against the one above, whichever stripe that is in
                     const std::uint8_t* q = f.ptr<std::uint8_t>(r - 1);
                     for (int c = 0; c < f.cols; ++c) {
                         const int d = p[c] - q[c];
                         b += d * d;
                     }
                 }
                 t.rf += a, t.cf += b;
             }
         }))
        rf += t.rf, cf += t.cf;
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
    double mi[2] = {0, 0};  // the two pairs side by side; summed in a fixed order
    cv::parallel_for_(cv::Range(0, 2), [&](const cv::Range& r) {
        for (int k = r.start; k < r.end; ++k) mi[k] = pairMi(k == 0 ? a : b, f);
    });
    return mi[0] + mi[1];
}

double featureMutualInformation(const cv::Mat& a, const cv::Mat& b, const cv::Mat& f, FmiFeature feature,
                                int window) {
    return detail::featureMutualInformationWith(detail::fmiKernel(), a, b, f, feature, window);
}

double detail::featureMutualInformationWith(const FmiKernel& kernel, const cv::Mat& a, const cv::Mat& b,
                                            const cv::Mat& f, FmiFeature feature, int window) {
    CV_Assert(a.type() == CV_8UC1 && b.type() == CV_8UC1 && f.type() == CV_8UC1);
    CV_Assert(window % 2 == 1 && window >= 1 && window <= kMaxWindow);
    const int w = window / 2;
    const int M = a.rows, N = a.cols;
    if (M < window || N < window) return 0.0;
    const int cols = std::max(N, kFmiRowPadding + 2 * w);
    const double* lg = log2Table().data();  // built once, before the workers read it
    const FmiRowSum rowSumOf = kernel.rowSum;
    std::vector<double> rowSum(static_cast<size_t>(M - 2 * w), 0.0);
    // Stripes of rows; each keeps the feature rows of its current window rows in a small ring
    // (whole feature images would be 3 x 16 MB at 2.7K, and their page faults cost ~20 % of FMI).
    constexpr int kStripes = 16;
    cv::parallel_for_(cv::Range(0, kStripes), [&](const cv::Range& range) {
        std::vector<int> ring(static_cast<size_t>(3 * window * cols));
        const cv::Mat* src[3] = {&a, &b, &f};
        auto slot = [&](int image, int y) {
            return ring.data() + (static_cast<size_t>(image) * window + y % window) * cols;
        };
        for (int stripe = range.start; stripe < range.end; ++stripe) {
            const int p0 = w + (M - 2 * w) * stripe / kStripes,
                      p1 = w + (M - 2 * w) * (stripe + 1) / kStripes;
            for (int p = p0; p < p1; ++p) {
                for (int y = p == p0 ? p - w : p + w; y <= p + w; ++y)
                    for (int image = 0; image < 3; ++image)
                        featureRow(src[image]->ptr<std::uint8_t>(y), N, feature, slot(image, y), cols);
                const int* rows[3][kMaxWindow];
                for (int image = 0; image < 3; ++image)
                    for (int dr = 0; dr < window; ++dr) rows[image][dr] = slot(image, p - w + dr);
                rowSum[static_cast<size_t>(p - w)] = rowSumOf(rows[0], rows[1], rows[2], w, N, lg);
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
