// Daubechies DWT: filter tables, index maps for the two boundary rules, polyphase line and
// column kernels (contiguous inner loops the compiler vectorises), 1-D and 2-D entry points.
#include "study/dwt.h"

#include <algorithm>
#include <cstring>

#include "core/fusion/simd_clones.h"
#include "study/dwt_kernels.h"

namespace hotgauge::fusion {

namespace {

// Reconstruction low-pass (scaling) filters h[n], sum sqrt(2), from the Daubechies tables as
// published (I. Daubechies, Ten Lectures on Wavelets, 1992, Table 6.1) and as printed in
// PyWavelets' wavelets_coeffs.template.h (see tests/data/daubechies.txt). The other three
// filters follow from the quadrature-mirror relations below.
constexpr double kDb1[2] = {7.071067811865475244008443621048490392848359376884740365883398e-01,
                            7.071067811865475244008443621048490392848359376884740365883398e-01};
constexpr double kDb2[4] = {4.829629131445341433748715998644486838169524195042022752011715e-01,
                            8.365163037378079055752937809168732034593703883484392934953414e-01,
                            2.241438680420133810259727622404003554678835181842717613871683e-01,
                            -1.294095225512603811744494188120241641745344506599652569070016e-01};
constexpr double kDb8[16] = {5.441584224310400995500940520299935503599554294733050397729280e-02,
                             3.128715909142999706591623755057177219497319740370229185698712e-01,
                             6.756307362972898068078007670471831499869115906336364227766759e-01,
                             5.853546836542067127712655200450981944303266678053369055707175e-01,
                             -1.582910525634930566738054787646630415774471154502826559735335e-02,
                             -2.840155429615469265162031323741647324684350124871451793599204e-01,
                             4.724845739132827703605900098258949861948011288770074644084096e-04,
                             1.287474266204784588570292875097083843022601575556488795577000e-01,
                             -1.736930100180754616961614886809598311413086529488394316977315e-02,
                             -4.408825393079475150676372323896350189751839190110996472750391e-02,
                             1.398102791739828164872293057263345144239559532934347169146368e-02,
                             8.746094047405776716382743246475640180402147081140676742686747e-03,
                             -4.870352993451574310422181557109824016634978512157003764736208e-03,
                             -3.917403733769470462980803573237762675229350073890493724492694e-04,
                             6.754494064505693663695475738792991218489630013558432103617077e-04,
                             -1.174767841247695337306282316988909444086693950311503927620013e-04};

struct FilterBank {
    int taps;
    double decLo[16], decHi[16], recLo[16], recHi[16];
};

// dec_lo[i] = rec_lo[L-1-i]; dec_hi[i] = (-1)^(i+1) rec_lo[i]; rec_hi[i] = dec_hi[L-1-i].
constexpr FilterBank makeBank(const double* h, int taps) {
    FilterBank fb{};
    fb.taps = taps;
    for (int i = 0; i < taps; ++i) {
        fb.recLo[i] = h[i];
        fb.decLo[i] = h[taps - 1 - i];
        fb.decHi[i] = (i % 2 == 0 ? -1.0 : 1.0) * h[i];
    }
    for (int i = 0; i < taps; ++i) fb.recHi[i] = fb.decHi[taps - 1 - i];
    return fb;
}

constexpr FilterBank kBanks[3] = {makeBank(kDb1, 2), makeBank(kDb2, 4), makeBank(kDb8, 16)};

const FilterBank& bankOf(Wavelet w) { return kBanks[static_cast<int>(w)]; }

// Sample index of position n (any integer) of the extended signal of length len.
inline int mapForward(long n, int len, DwtBoundary b) {
    if (b == DwtBoundary::Symmetric) {
        const long p = 2L * len;
        const long m = ((n % p) + p) % p;
        return static_cast<int>(m < len ? m : p - 1 - m);
    }
    const long period = len + (len & 1);
    const long m = ((n % period) + period) % period;
    return static_cast<int>(m >= len ? len - 1 : m);
}

// Coefficient index of position q in the inverse: periodic for periodization; the symmetric
// inverse never leaves [0, n) (the formula is PyWavelets' "valid" part of the upsampled
// convolution; the PyWavelets tests hold it to that), so the clamp only guards against a bug.
inline int mapInverse(long q, int n, DwtBoundary b) {
    if (b == DwtBoundary::Periodization) return static_cast<int>(((q % n) + n) % n);
    return static_cast<int>(std::clamp<long>(q, 0, n - 1));
}

// Forward: o[k] = sum_j f[j] x[2k + off - j]; inverse: x[i] = sum_{j : i+j-off even} f[j] c[(i+j-off)/2].
inline int offsetOf(int taps, DwtBoundary b) { return b == DwtBoundary::Symmetric ? 1 : taps / 2; }

// The filter kernels: every output is a sum over the taps of a coefficient times a source run
// (a shifted even/odd half-line, or a whole row). They go block by block of one vector (Lanes
// below), keeping the block's accumulators in registers over all taps and storing each output
// once (a multiply-add pass over the whole run per tap would read and write every output 16
// times for db8). The sums run over the taps in ascending order. Always inlined: so they are
// compiled into each AVX clone of their callers instead of as baseline code.
// The vector type only passes between always-inline functions of this file, so GCC's note that
// its by-value ABI differs between targets does not apply.
#pragma GCC diagnostic ignored "-Wpsabi"

// 32 bytes: one AVX2 register, two SSE2 ones, half an AVX-512 one. GCC 12 lowers the halves of
// 64-byte vectors badly for AVX2 (several times slower there), and on AVX-512 the two widths run
// alike (figures: docs/performance.md).
template <typename T>
struct Lanes {
    typedef T V __attribute__((vector_size(32)));
    static constexpr int n = 32 / sizeof(T);
};

template <typename T>
[[gnu::always_inline]] inline typename Lanes<T>::V loadV(const T* p) {
    typename Lanes<T>::V v;
    std::memcpy(&v, p, sizeof v);
    return v;
}

template <typename T>
[[gnu::always_inline]] inline void storeV(T* p, const typename Lanes<T>::V& v) {
    std::memcpy(p, &v, sizeof v);
}

constexpr int kMaxTaps = 16;

// lo[k] = sum_j fl[j] src[j][k], hi[k] = sum_j fh[j] src[j][k].
template <typename T>
[[gnu::always_inline]] inline void firPair(T* __restrict lo, T* __restrict hi, const T* const* src,
                                           const T* fl, const T* fh, int taps, int n) {
    using V = typename Lanes<T>::V;
    constexpr int W = Lanes<T>::n;
    int k = 0;
    for (; k + W <= n; k += W) {
        V a = {}, b = {};
        for (int j = 0; j < taps; ++j) {
            const V x = loadV(src[j] + k);
            a += fl[j] * x;
            b += fh[j] * x;
        }
        storeV(lo + k, a);
        storeV(hi + k, b);
    }
    for (; k < n; ++k) {
        T a = 0, b = 0;
        for (int j = 0; j < taps; ++j) a += fl[j] * src[j][k], b += fh[j] * src[j][k];
        lo[k] = a, hi[k] = b;
    }
}

// The four bands of one forward column step: A = sum fl l_j, H = sum fh l_j, V = sum fl h_j,
// D = sum fh h_j.
template <typename T>
[[gnu::always_inline]] inline void firQuad(T* __restrict oA, T* __restrict oH, T* __restrict oV,
                                           T* __restrict oD, const T* const* l, const T* const* h,
                                           const T* fl, const T* fh, int taps, int n) {
    using V = typename Lanes<T>::V;
    constexpr int W = Lanes<T>::n;
    int k = 0;
    for (; k + W <= n; k += W) {
        V a = {}, b = {}, c = {}, d = {};
        for (int j = 0; j < taps; ++j) {
            const V x = loadV(l[j] + k), y = loadV(h[j] + k);
            a += fl[j] * x;
            b += fh[j] * x;
            c += fl[j] * y;
            d += fh[j] * y;
        }
        storeV(oA + k, a);
        storeV(oH + k, b);
        storeV(oV + k, c);
        storeV(oD + k, d);
    }
    for (; k < n; ++k) {
        T a = 0, b = 0, c = 0, d = 0;
        for (int j = 0; j < taps; ++j) {
            a += fl[j] * l[j][k], b += fh[j] * l[j][k];
            c += fl[j] * h[j][k], d += fh[j] * h[j][k];
        }
        oA[k] = a, oH[k] = b, oV[k] = c, oD[k] = d;
    }
}

// x[k] = sum_j (fl[j] p[j][k] + fh[j] q[j][k]); with y the same over r and s (nullptr: none).
template <typename T>
[[gnu::always_inline]] inline void firSum(T* __restrict x, T* __restrict y, const T* const* p,
                                          const T* const* q, const T* const* r, const T* const* s,
                                          const T* fl, const T* fh, int taps, int n) {
    using V = typename Lanes<T>::V;
    constexpr int W = Lanes<T>::n;
    int k = 0;
    for (; k + W <= n; k += W) {
        V a = {}, b = {};
        for (int j = 0; j < taps; ++j) a += fl[j] * loadV(p[j] + k) + fh[j] * loadV(q[j] + k);
        if (y)
            for (int j = 0; j < taps; ++j) b += fl[j] * loadV(r[j] + k) + fh[j] * loadV(s[j] + k);
        storeV(x + k, a);
        if (y) storeV(y + k, b);
    }
    for (; k < n; ++k) {
        T a = 0, b = 0;
        for (int j = 0; j < taps; ++j) a += fl[j] * p[j][k] + fh[j] * q[j][k];
        x[k] = a;
        if (y) {
            for (int j = 0; j < taps; ++j) b += fl[j] * r[j][k] + fh[j] * s[j][k];
            y[k] = b;
        }
    }
}

template <typename T>
HOTGAUGE_SIMD_CLONES void forwardLine(const T* x, int len, int n, const WaveletFilters& f, DwtBoundary b,
                                      T* lo, T* hi, detail::LineScratch<T>& s) {
    const int L = f.taps, P = L, off = offsetOf(L, b);
    const int E = len + 2 * P;
    T* ext = s.ext.data();
    for (int i = 0; i < P; ++i) ext[i] = x[mapForward(i - P, len, b)];
    std::copy(x, x + len, ext + P);
    for (int i = len; i < len + P; ++i) ext[P + i] = x[mapForward(i, len, b)];
    const int halfE = (E + 1) / 2;
    T* ev = s.ev.data();
    T* od = s.od.data();
    for (int m = 0; m < E / 2; ++m) ev[m] = ext[2 * m], od[m] = ext[2 * m + 1];
    if (E & 1) ev[halfE - 1] = ext[E - 1], od[halfE - 1] = 0;
    const T* src[kMaxTaps];
    T fl[kMaxTaps], fh[kMaxTaps];
    for (int j = 0; j < L; ++j) {
        const int t = P + off - j;
        src[j] = (t % 2 == 0) ? ev + t / 2 : od + (t - 1) / 2;
        fl[j] = static_cast<T>(f.decLo[j]), fh[j] = static_cast<T>(f.decHi[j]);
    }
    firPair<T>(lo, hi, src, fl, fh, L, n);
}

// x[0 .. outLen) from cA, cD (n each).
template <typename T>
HOTGAUGE_SIMD_CLONES void inverseLine(const T* cA, const T* cD, int n, const WaveletFilters& f, DwtBoundary b,
                                      T* x, int outLen, detail::LineScratch<T>& s) {
    const int L = f.taps, off = offsetOf(L, b), Q = L / 2 + 1;
    T* a = s.a.data();
    T* d = s.d.data();
    for (int q = -Q; q < n + Q; ++q) {
        const bool inside = q >= 0 && q < n;
        const int src = inside ? q : (b == DwtBoundary::Periodization ? mapInverse(q, n, b) : -1);
        a[Q + q] = src >= 0 ? cA[src] : T(0);
        d[Q + q] = src >= 0 ? cD[src] : T(0);
    }
    for (int p = 0; p < 2; ++p) {
        const int count = (outLen - p + 1) / 2;  // outputs 2m + p < outLen
        T* xp = p == 0 ? s.x0.data() : s.x1.data();
        const T* sa[kMaxTaps];
        const T* sd[kMaxTaps];
        T fl[kMaxTaps], fh[kMaxTaps];
        int taps = 0;
        for (int j = 0; j < L; ++j) {
            if (((p + j - off) % 2 + 2) % 2 != 0) continue;
            const int sh = (p + j - off) / 2;  // exact: p + j - off is even
            sa[taps] = a + Q + sh;
            sd[taps] = d + Q + sh;
            fl[taps] = static_cast<T>(f.decLo[j]), fh[taps] = static_cast<T>(f.decHi[j]);
            ++taps;
        }
        firSum<T>(xp, nullptr, sa, sd, nullptr, nullptr, fl, fh, taps, count);
    }
    const T* x0 = s.x0.data();
    const T* x1 = s.x1.data();
    for (int i = 0; i + 1 < outLen; i += 2) x[i] = x0[i / 2], x[i + 1] = x1[i / 2];
    if (outLen & 1) x[outLen - 1] = x0[outLen / 2];
}

// One output row k of the forward column pass: whole rows of the row-pass output, weighted
// and summed, vectorised along x.
template <typename T>
HOTGAUGE_SIMD_CLONES void forwardColumnRow(const cv::Mat& lo, const cv::Mat& hi, int k,
                                           const WaveletFilters& f, DwtBoundary b, Dwt2Bands& out) {
    const int R = lo.rows, c = lo.cols, L = f.taps, off = offsetOf(L, b);
    T* oA = out.cA.ptr<T>(k);
    T* oH = out.cH.ptr<T>(k);
    T* oV = out.cV.ptr<T>(k);
    T* oD = out.cD.ptr<T>(k);
    const T* l[kMaxTaps];
    const T* h[kMaxTaps];
    T fl[kMaxTaps], fh[kMaxTaps];
    for (int j = 0; j < L; ++j) {
        const int row = mapForward(2L * k + off - j, R, b);
        l[j] = lo.ptr<T>(row), h[j] = hi.ptr<T>(row);
        fl[j] = static_cast<T>(f.decLo[j]), fh[j] = static_cast<T>(f.decHi[j]);
    }
    firQuad<T>(oA, oH, oV, oD, l, h, fl, fh, L, c);
}

// One output row i of the inverse column pass: (cA, cH) -> low row, (cV, cD) -> high row.
template <typename T>
HOTGAUGE_SIMD_CLONES void inverseColumnRow(const Dwt2Bands& in, int i, const WaveletFilters& f, DwtBoundary b,
                                           cv::Mat& lo, cv::Mat& hi) {
    const int r = in.cA.rows, c = in.cA.cols, L = f.taps, off = offsetOf(L, b);
    const T* pa[kMaxTaps];
    const T* ph[kMaxTaps];
    const T* pv[kMaxTaps];
    const T* pd[kMaxTaps];
    T fl[kMaxTaps], fh[kMaxTaps];
    int taps = 0;
    for (int j = 0; j < L; ++j) {
        const int num = i + j - off;
        if (((num % 2) + 2) % 2 != 0) continue;
        const int q = mapInverse(num / 2, r, b);
        pa[taps] = in.cA.ptr<T>(q), ph[taps] = in.cH.ptr<T>(q), pv[taps] = in.cV.ptr<T>(q),
        pd[taps] = in.cD.ptr<T>(q);
        fl[taps] = static_cast<T>(f.decLo[j]), fh[taps] = static_cast<T>(f.decHi[j]);
        ++taps;
    }
    // (cA, cH) -> low row, (cV, cD) -> high row.
    firSum<T>(lo.ptr<T>(i), hi.ptr<T>(i), pa, ph, pv, pd, fl, fh, taps, c);
}

template <typename T>
int depthOf() {
    return sizeof(T) == 4 ? CV_32F : CV_64F;
}

}  // namespace

WaveletFilters waveletFilters(Wavelet w) {
    const FilterBank& fb = bankOf(w);
    return {fb.taps, fb.decLo, fb.decHi, fb.recLo, fb.recHi};
}

int waveletTaps(Wavelet w) { return bankOf(w).taps; }

const char* waveletName(Wavelet w) {
    switch (w) {
        case Wavelet::Db1:
            return "db1";
        case Wavelet::Db2:
            return "db2";
        case Wavelet::Db8:
            return "db8";
    }
    return "?";
}

int dwtLength(int n, int taps, DwtBoundary b) {
    return b == DwtBoundary::Symmetric ? (n + taps - 1) / 2 : (n + 1) / 2;
}

int idwtLength(int coeffs, int taps, DwtBoundary b) {
    return b == DwtBoundary::Symmetric ? 2 * coeffs - taps + 2 : 2 * coeffs;
}

namespace detail {

template <typename T>
void DwtWorkspace<T>::reserve(int maxLen, int taps) {
    const size_t need = static_cast<size_t>(maxLen + 4 * taps + 8);
    for (LineScratch<T>& s : lines) {
        for (std::vector<T>* v : {&s.ext, &s.ev, &s.od, &s.a, &s.d, &s.x0, &s.x1})
            if (v->size() < need) v->resize(need);
    }
}

template <typename T>
void forwardLevel(const cv::Mat& x, const WaveletFilters& f, DwtBoundary b, Dwt2Bands& out,
                  DwtWorkspace<T>& ws) {
    CV_Assert(x.channels() == 1 && x.depth() == depthOf<T>());
    const int R = x.rows, C = x.cols, L = f.taps;
    const int r = dwtLength(R, L, b), c = dwtLength(C, L, b);
    ws.reserve(std::max(R, C), L);
    const int type = depthOf<T>();
    ws.lo.create(R, c, type);
    ws.hi.create(R, c, type);
    for (cv::Mat* m : {&out.cA, &out.cH, &out.cV, &out.cD}) m->create(r, c, type);
    // Rows (axis 1): each row into its low and high halves.
    cv::parallel_for_(cv::Range(0, kStripes), [&](const cv::Range& range) {
        for (int s = range.start; s < range.end; ++s) {
            const int y0 = R * s / kStripes, y1 = R * (s + 1) / kStripes;
            for (int y = y0; y < y1; ++y)
                forwardLine<T>(x.ptr<T>(y), C, c, f, b, ws.lo.template ptr<T>(y), ws.hi.template ptr<T>(y),
                               ws.lines[s]);
        }
    });
    // Columns (axis 0).
    cv::parallel_for_(cv::Range(0, r), [&](const cv::Range& range) {
        for (int k = range.start; k < range.end; ++k) forwardColumnRow<T>(ws.lo, ws.hi, k, f, b, out);
    });
}

template <typename T>
void inverseLevel(const Dwt2Bands& in, const WaveletFilters& f, DwtBoundary b, cv::Size crop, cv::Mat& x,
                  DwtWorkspace<T>& ws) {
    const int r = in.cA.rows, c = in.cA.cols, L = f.taps;
    for (const cv::Mat* m : {&in.cH, &in.cV, &in.cD})
        CV_Assert(m->size() == in.cA.size() && m->type() == in.cA.type());
    CV_Assert(in.cA.channels() == 1 && in.cA.depth() == depthOf<T>());
    const int R = std::min(idwtLength(r, L, b), crop.height > 0 ? crop.height : 1 << 30);
    const int C = std::min(idwtLength(c, L, b), crop.width > 0 ? crop.width : 1 << 30);
    ws.reserve(std::max(std::max(R, C), std::max(r, c)), L);
    const int type = depthOf<T>();
    ws.lo.create(R, c, type);
    ws.hi.create(R, c, type);
    x.create(R, C, type);
    // Columns (axis 0).
    cv::parallel_for_(cv::Range(0, R), [&](const cv::Range& range) {
        for (int i = range.start; i < range.end; ++i) inverseColumnRow<T>(in, i, f, b, ws.lo, ws.hi);
    });
    // Rows (axis 1).
    cv::parallel_for_(cv::Range(0, kStripes), [&](const cv::Range& range) {
        for (int s = range.start; s < range.end; ++s) {
            const int y0 = R * s / kStripes, y1 = R * (s + 1) / kStripes;
            for (int y = y0; y < y1; ++y)
                inverseLine<T>(ws.lo.template ptr<T>(y), ws.hi.template ptr<T>(y), c, f, b, x.ptr<T>(y), C,
                               ws.lines[s]);
        }
    });
}

template struct DwtWorkspace<float>;
template struct DwtWorkspace<double>;
template void forwardLevel<float>(const cv::Mat&, const WaveletFilters&, DwtBoundary, Dwt2Bands&,
                                  DwtWorkspace<float>&);
template void forwardLevel<double>(const cv::Mat&, const WaveletFilters&, DwtBoundary, Dwt2Bands&,
                                   DwtWorkspace<double>&);
template void inverseLevel<float>(const Dwt2Bands&, const WaveletFilters&, DwtBoundary, cv::Size, cv::Mat&,
                                  DwtWorkspace<float>&);
template void inverseLevel<double>(const Dwt2Bands&, const WaveletFilters&, DwtBoundary, cv::Size, cv::Mat&,
                                   DwtWorkspace<double>&);

}  // namespace detail

void dwt1d(std::span<const double> x, Wavelet w, DwtBoundary b, std::vector<double>& cA,
           std::vector<double>& cD) {
    const WaveletFilters f = waveletFilters(w);
    const int len = static_cast<int>(x.size());
    const int n = dwtLength(len, f.taps, b);
    detail::LineScratch<double> s;
    for (std::vector<double>* v : {&s.ext, &s.ev, &s.od})
        v->resize(static_cast<size_t>(len + 4 * f.taps + 8));
    cA.resize(static_cast<size_t>(n));
    cD.resize(static_cast<size_t>(n));
    forwardLine<double>(x.data(), len, n, f, b, cA.data(), cD.data(), s);
}

void idwt1d(std::span<const double> cA, std::span<const double> cD, Wavelet w, DwtBoundary b,
            std::vector<double>& x) {
    CV_Assert(cA.size() == cD.size());
    const WaveletFilters f = waveletFilters(w);
    const int n = static_cast<int>(cA.size());
    const int len = idwtLength(n, f.taps, b);
    detail::LineScratch<double> s;
    for (std::vector<double>* v : {&s.a, &s.d, &s.x0, &s.x1})
        v->resize(static_cast<size_t>(len + n + 4 * f.taps + 8));
    x.resize(static_cast<size_t>(std::max(len, 0)));
    if (len > 0) inverseLine<double>(cA.data(), cD.data(), n, f, b, x.data(), len, s);
}

void dwt2(const cv::Mat& x, Wavelet w, DwtBoundary b, Dwt2Bands& out) {
    const WaveletFilters f = waveletFilters(w);
    if (x.depth() == CV_32F) {
        detail::DwtWorkspace<float> ws;
        detail::forwardLevel<float>(x, f, b, out, ws);
    } else {
        detail::DwtWorkspace<double> ws;
        detail::forwardLevel<double>(x, f, b, out, ws);
    }
}

void idwt2(const Dwt2Bands& in, Wavelet w, DwtBoundary b, cv::Mat& x) {
    const WaveletFilters f = waveletFilters(w);
    if (in.cA.depth() == CV_32F) {
        detail::DwtWorkspace<float> ws;
        detail::inverseLevel<float>(in, f, b, cv::Size(), x, ws);
    } else {
        detail::DwtWorkspace<double> ws;
        detail::inverseLevel<double>(in, f, b, cv::Size(), x, ws);
    }
}

}  // namespace hotgauge::fusion
