// FFT fusion: the 2-D DCT-II of each input through one real 2-D FFT (Makhoul's reordering and
// twiddle), per-coefficient selection, and the DCT-III back through one inverse real FFT.
#include "core/fusion/fft_fusion.h"

#include <fftw3.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdlib>
#include <mutex>
#include <numbers>
#include <vector>

#include "core/fusion/simd_clones.h"

namespace hotgauge::fusion {

namespace {

using cf = std::complex<float>;
using cd = std::complex<double>;

// FFTW's global set-up: threads support and a thread-safe planner, once per process.
void initFftw() {
    static std::once_flag once;
    std::call_once(once, [] {
        fftwf_init_threads();
        fftwf_make_planner_thread_safe();
    });
}

// Estimated plans (the engine's band fusers) add FFTW_NO_BUFFERING (fftw3.h, "beyond-guru"
// flags): the estimate picks FFTW's `dft-buffered` solver for strided columns at some sizes, and
// it mallocs its buffer on every call: the band's inverse column DFTs (H = 96 or 120, one 1-D
// plan per column of the half spectrum) allocated 193 times per pair. Without buffering the
// planner takes strided codelets (`dft-directbuf`, buffer on the stack); plans that had not
// buffered are the same plan, bit for bit (tests/alloc counts fuse()'s allocations; docs/fusion.md).
// Measured plans keep FFTW's choice: at 2704x1520 its buffered column plans are the faster
// (docs/performance.md) and do not allocate per column.
unsigned flagsOf(FftPlanEffort e) {
    switch (e) {
        case FftPlanEffort::Estimate:
            return FFTW_ESTIMATE | FFTW_NO_BUFFERING;
        case FftPlanEffort::Measure:
            return FFTW_MEASURE;
        case FftPlanEffort::Patient:
            return FFTW_PATIENT;
    }
    return FFTW_MEASURE;
}

// Makhoul's reordering: even samples ascending, then odd samples descending. The N-point DFT
// of the reordered signal carries the DCT-II of the original (J. Makhoul, "A fast cosine
// transform in one and two dimensions", IEEE Trans. ASSP 28(1), 1980).
inline int makhoulSource(int n, int N) { return n < (N + 1) / 2 ? 2 * n : 2 * N - 2 * n - 1; }

// Largest prime factor of n.
int largestPrime(int n) {
    int p = 1;
    for (int f = 2; f * f <= n; ++f)
        while (n % f == 0) p = f, n /= f;
    return n > 1 ? n : p;
}

// FFTW has SIMD codelets for small radices only; a prime factor of 17 or more in the column
// length (1520 = 80 * 19) falls back to its scalar generic DFT, column by column, which is
// 2.8x slower than the columns of 1536 on this machine. Such a factor is split off here and
// done as one radix-p pass vectorised across the columns; FFTW does the rest. Up to 31 the
// radix-p pass (p^2/2 multiply-adds per point) stays cheaper than FFTW's fallback.
int splitPrime(int H) {
    const int p = largestPrime(H);
    return (p >= 17 && p <= 31 && p < H) ? p : 1;
}

// Run body over [0, n) in stripes: on cv::parallel_for_ when more than one thread is allowed.
template <typename F>
void forStripes(int n, int threads, F&& body) {
    if (threads <= 1 || n < 2) {
        body(0, n);
        return;
    }
    cv::parallel_for_(
        cv::Range(0, n), [&](const cv::Range& r) { body(r.start, r.end); }, threads * 4);
}

// One radix-p Cooley-Tukey step along the columns, in place, the p-point DFTs vectorised across
// a chunk of columns. Forward: x[N2 n1 + n2] -> p-point DFT over n1, times exp(-2 pi i n2 k/H),
// into row N2 k + n2. Inverse: the conjugate twiddle first, then the p-point backward DFT.
// Symmetric form: with s_j = x_j + x_{p-j}, d_j = x_j - x_{p-j}, X_k = x_0 + sum_j cos s_j
// -/+ i sum_j sin d_j, so X_k and X_{p-k} share the two sums (half the multiplies).
constexpr int kRadixChunk = 64;  // complex columns per block: p rows of it stay in L1
constexpr int kMaxRadix = 31;

// Written on generic vectors of F floats because GCC's own vectorisation of the accumulation
// loop was lost to unroll-and-jam: 16 (one AVX-512 register) for the AVX-512 build, 8 (one AVX2
// register, two SSE ones) for the others (simd_clones.h).
using v16 = float __attribute__((vector_size(64)));
using v8 = float __attribute__((vector_size(32)));

// rows[k]: the block's k-th row (len complex values), tw[k]: its twiddle.
template <class vf>
[[gnu::always_inline]] inline void radixBlockOn(float* const* rows, int p, int len, const cf* tw,
                                                const float* cosT, const float* sinT, bool forward) {
    constexpr int kFloats = sizeof(vf) / sizeof(float);
    constexpr int kVec = 2 * kRadixChunk / kFloats;      // vectors per block row, a multiple of 4
    const int h = (p - 1) / 2, fl = 2 * len, nv = kVec;  // a short last chunk is padded with zeros
    vf t[kMaxRadix][kVec], s[kMaxRadix / 2][kVec], d[kMaxRadix / 2][kVec], A[kVec], B[kVec];
    for (int k = 0; k < p; ++k) {
        float* tk = reinterpret_cast<float*>(t[k]);
        const float* src = rows[k];
        if (forward) {
            std::copy(src, src + fl, tk);
        } else {
            const float wr = tw[k].real(), wi = -tw[k].imag();
            for (int m = 0; m < len; ++m) {
                const float re = src[2 * m], im = src[2 * m + 1];
                tk[2 * m] = re * wr - im * wi;
                tk[2 * m + 1] = re * wi + im * wr;
            }
        }
        std::fill(tk + fl, tk + kFloats * nv, 0.0f);  // computed, never stored
    }
    for (int j = 1; j <= h; ++j)
        for (int v = 0; v < nv; ++v) s[j - 1][v] = t[j][v] + t[p - j][v], d[j - 1][v] = t[j][v] - t[p - j][v];
    // X = A - i bsign B, the forward pass also times the twiddle of the output row.
    auto store = [&](int k, float bsign) {
        float* dst = rows[k];
        const float* a = reinterpret_cast<const float*>(A);
        const float* b = reinterpret_cast<const float*>(B);
        const float wr = forward ? tw[k].real() : 1.0f, wi = forward ? tw[k].imag() : 0.0f;
        for (int m = 0; m < len; ++m) {
            const float xr = a[2 * m] + bsign * b[2 * m + 1];
            const float xi = a[2 * m + 1] - bsign * b[2 * m];
            dst[2 * m] = xr * wr - xi * wi;
            dst[2 * m + 1] = xr * wi + xi * wr;
        }
    };
    for (int v = 0; v < nv; ++v) {
        A[v] = t[0][v];
        for (int j = 0; j < h; ++j) A[v] += s[j][v];
        B[v] = vf{};
    }
    store(0, 0.0f);
    const float sg = forward ? 1.0f : -1.0f;  // exp(-i...) forward, exp(+i...) inverse
    for (int k = 1; k <= h; ++k) {
        // Four vectors of A and B at a time stay in registers over the j sum.
        for (int v0 = 0; v0 < nv; v0 += 4) {
            vf a[4], b[4];
            for (int i = 0; i < 4; ++i) a[i] = t[0][v0 + i], b[i] = vf{};
            for (int j = 1; j <= h; ++j) {
                const int m0 = (j * k) % p;
                const float c = cosT[m0], sn = sinT[m0];
                for (int i = 0; i < 4; ++i) a[i] += c * s[j - 1][v0 + i], b[i] += sn * d[j - 1][v0 + i];
            }
            for (int i = 0; i < 4; ++i) A[v0 + i] = a[i], B[v0 + i] = b[i];
        }
        store(k, sg);
        store(p - k, -sg);
    }
}

HOTGAUGE_SIMD_CLONES
void radixBlockNarrow(float* const* rows, int p, int len, const cf* tw, const float* cosT, const float* sinT,
                      bool forward) {
    radixBlockOn<v8>(rows, p, len, tw, cosT, sinT, forward);
}

#if HOTGAUGE_SIMD_WIDE_DISPATCH
HOTGAUGE_SIMD_WIDE
void radixBlockWide(float* const* rows, int p, int len, const cf* tw, const float* cosT, const float* sinT,
                    bool forward) {
    radixBlockOn<v16>(rows, p, len, tw, cosT, sinT, forward);
}
#endif

}  // namespace

std::span<const detail::RadixBuild> detail::radixBuilds() {
    static const RadixBuild builds[] = {
#if HOTGAUGE_SIMD_WIDE_DISPATCH
        {"64-byte vectors (AVX-512)", radixBlockWide, simdWideRunsHere},
#endif
        {"32-byte vectors", radixBlockNarrow, [] { return true; }},
    };
    return builds;
}

namespace {

void radixBlock(float* const* rows, int p, int len, const cf* tw, const float* cosT, const float* sinT,
                bool forward) {
    static const detail::RadixBlock run = [] {
        for (const detail::RadixBuild& b : detail::radixBuilds())
            if (b.runsHere()) return b.run;
        return detail::radixBuilds().back().run;
    }();
    run(rows, p, len, tw, cosT, sinT, forward);
}

// Rows k1 and H-k1 (k1 not 0 nor H/2), columns 1 .. (W-1)/2: each column k2 holds X = V(k1,k2)
// and Y = V(H-k1,k2), whose conjugates are V(H-k1,W-k2) and V(k1,W-k2). With a1 = w1(k1),
// a2 = w2(k2), P = a2 X, Q = a2 Y, using w1(H-k1) = -i conj(a1) and w2(W-k2) = -i conj(a2):
//   C(k1,k2) = Re(a1 (P + conj Q))          C(k1,W-k2) = -Im(a1 (P - conj Q))
//   C(H-k1,k2) = Im(conj(a1) (Q + conj P))  C(H-k1,W-k2) = Re(conj(a1) (Q - conj P))
// and back, from the selected c1..c4 (same order):
//   X' = conj(a1 a2) (c1 - c4 - i (c2 + c3)),  Y' = i a1 conj(a2) (c3 - c2 - i (c4 + c1)).
// XA, YA: rows k1, H-k1 of a's spectrum (fused result written back); XB, YB: b's; A2: w2 as
// re/im pairs; a1 = w1(k1).
HOTGAUGE_SIMD_CLONES
void fuseRowPair(float* XA, float* YA, const float* XB, const float* YB, const float* A2, float a1r,
                 float a1i, int last) {
    // Plain float arithmetic on re/im pairs so the compiler vectorises the loop.
    for (int k = 1; k <= last; ++k) {
        const float a2r = A2[2 * k], a2i = A2[2 * k + 1];
        float c[2][4];
        const float* srcX[2] = {XA, XB};
        const float* srcY[2] = {YA, YB};
        for (int m = 0; m < 2; ++m) {
            const float xr = srcX[m][2 * k], xi = srcX[m][2 * k + 1];
            const float yr = srcY[m][2 * k], yi = srcY[m][2 * k + 1];
            const float pr = a2r * xr - a2i * xi, pi = a2r * xi + a2i * xr;
            const float qr = a2r * yr - a2i * yi, qi = a2r * yi + a2i * yr;
            // a1 (P + conj Q): re
            const float u1r = pr + qr, u1i = pi - qi;
            c[m][0] = a1r * u1r - a1i * u1i;
            // -Im(a1 (P - conj Q))
            const float u2r = pr - qr, u2i = pi + qi;
            c[m][1] = -(a1r * u2i + a1i * u2r);
            // Im(conj(a1) (Q + conj P))
            const float u3r = qr + pr, u3i = qi - pi;
            c[m][2] = a1r * u3i - a1i * u3r;
            // Re(conj(a1) (Q - conj P))
            const float u4r = qr - pr, u4i = qi + pi;
            c[m][3] = a1r * u4r + a1i * u4i;
        }
        float s[4];
        for (int j = 0; j < 4; ++j) s[j] = std::abs(c[1][j]) > std::abs(c[0][j]) ? c[1][j] : c[0][j];
        // X' = conj(a1 a2) (s1 - s4 - i (s2 + s3))
        const float br = a1r * a2r - a1i * a2i, bi = -(a1r * a2i + a1i * a2r);  // conj(a1 a2)
        const float er = s[0] - s[3], ei = -(s[1] + s[2]);
        XA[2 * k] = br * er - bi * ei;
        XA[2 * k + 1] = br * ei + bi * er;
        // Y' = i a1 conj(a2) (s3 - s2 - i (s4 + s1))
        const float gr0 = a1r * a2r + a1i * a2i, gi0 = a1i * a2r - a1r * a2i;  // a1 conj(a2)
        const float gr = -gi0, gi = gr0;                                       // times i
        const float fr = s[2] - s[1], fi = -(s[3] + s[0]);
        YA[2 * k] = gr * fr - gi * fi;
        YA[2 * k + 1] = gr * fi + gi * fr;
    }
}

// Makhoul reordering of one row: even samples ascending, then odd ones descending.
HOTGAUGE_SIMD_CLONES
void reorderRow(const float* src, float* dst, int W) {
    const int h = (W + 1) / 2;
    for (int n = 0; n < h; ++n) dst[n] = src[2 * n];
    for (int n = h; n < W; ++n) dst[n] = src[2 * W - 2 * n - 1];
}

HOTGAUGE_SIMD_CLONES
void unreorderRow(const float* src, float* dst, int W, float scale) {
    const int h = (W + 1) / 2;
    for (int n = 0; n < h; ++n) dst[2 * n] = src[n] * scale;
    for (int n = h; n < W; ++n) dst[2 * W - 2 * n - 1] = src[n] * scale;
}

}  // namespace

struct FftFuser::Impl {
    int H = 0, W = 0, Wc = 0;  // image size; complex columns of the half spectrum
    int p = 1, N2 = 0;         // column length H = p * N2 (p = 1: FFTW does all of it)
    int threads = 1;
    float* ra = nullptr;          // reordered input a; the inverse lands here too
    float* rb = nullptr;          // reordered input b
    fftwf_complex* va = nullptr;  // half spectra (rows of Wc), rows in storage order rowOf
    fftwf_complex* vb = nullptr;
    fftwf_plan rowsForward = nullptr, rowsInverse = nullptr;  // batched 1-D r2c / c2r along x
    fftwf_plan colsForward = nullptr, colsInverse = nullptr;  // batched N2-point DFTs along y
    std::vector<int> rowOf;         // frequency k1 -> storage row (k1 = k1a + p k1b -> N2 k1a + k1b)
    std::vector<int> srcRow;        // Makhoul reordering of the rows
    std::vector<cf> w1, w2;         // exp(-i pi k / (2N)) per axis (k < H, k < W)
    std::vector<cf> twiddle;        // radix-p pass: exp(-2 pi i n2 k / H), [n2 * p + k]
    std::vector<float> cosT, sinT;  // radix-p pass: cos / sin (2 pi m / p)

    ~Impl() {
        for (fftwf_plan pl : {rowsForward, rowsInverse, colsForward, colsInverse})
            if (pl) fftwf_destroy_plan(pl);
        fftwf_free(ra);
        fftwf_free(rb);
        fftwf_free(va);
        fftwf_free(vb);
    }

    cf* spec(fftwf_complex* v, int k1) const {
        return reinterpret_cast<cf*>(v) + static_cast<size_t>(rowOf[static_cast<size_t>(k1)]) * Wc;
    }

    void radixPass(fftwf_complex* v, bool forward) const {
        const int chunks = (Wc + kRadixChunk - 1) / kRadixChunk;
        forStripes(N2 * chunks, threads, [&](int begin, int end) {
            float* rows[kMaxRadix];
            for (int job = begin; job < end; ++job) {
                const int n2 = job / chunks, c0 = (job % chunks) * kRadixChunk;
                for (int k = 0; k < p; ++k)
                    rows[k] = reinterpret_cast<float*>(v + (static_cast<size_t>(N2) * k + n2) * Wc + c0);
                radixBlock(rows, p, std::min(kRadixChunk, Wc - c0),
                           twiddle.data() + static_cast<size_t>(n2) * p, cosT.data(), sinT.data(), forward);
            }
        });
    }
    void forwardColumns(fftwf_complex* v) const {
        if (p > 1) radixPass(v, true);
        fftwf_execute_dft(colsForward, v, v);
    }
    void inverseColumns(fftwf_complex* v) const {
        fftwf_execute_dft(colsInverse, v, v);
        if (p > 1) radixPass(v, false);
    }
    void selectEdge(int k1, int k2);
    void selectInterior(int k1) {
        const cf a1 = w1[static_cast<size_t>(k1)];
        fuseRowPair(reinterpret_cast<float*>(spec(va, k1)), reinterpret_cast<float*>(spec(va, H - k1)),
                    reinterpret_cast<const float*>(spec(vb, k1)),
                    reinterpret_cast<const float*>(spec(vb, H - k1)),
                    reinterpret_cast<const float*>(w2.data()), a1.real(), a1.imag(), (W - 1) / 2);
    }
};

// Quartet {k1, H-k1} x {k2, W-k2} where one of them is its own partner or a zero index (the
// first and middle rows and columns): the general formulas, element by element, in double.
// C(k1,k2) = Re(w1(k1) (w2(k2) V(k1,k2) + conj(w2(k2)) V(k1,-k2))) is half FFTW's REDFT10
// coefficient; V(k1,k2) = conj(w1 w2) (C(k1,k2) - C(-k1,-k2) - i (C(k1,-k2) + C(-k1,k2))),
// with C at the negated index 0 being zero, is twice the spectrum of the reordered signal.
void FftFuser::Impl::selectEdge(int k1, int k2) {
    int R[2] = {k1, H - k1}, K[2] = {k2, W - k2};
    const int nr = (k1 != 0 && H - k1 != k1) ? 2 : 1;
    const int nc = (k2 != 0 && W - k2 != k2) ? 2 : 1;
    auto full = [&](fftwf_complex* v, int r, int c) -> cd {  // V over the whole (r, c) plane
        if (c <= W / 2) return cd(spec(v, r)[c]);
        return std::conj(cd(spec(v, (H - r) % H)[W - c]));
    };
    auto w1d = [&](int k) { return std::polar(1.0, -std::numbers::pi * k / (2.0 * H)); };
    auto w2d = [&](int k) { return std::polar(1.0, -std::numbers::pi * k / (2.0 * W)); };
    double C[2][2];
    for (int i = 0; i < nr; ++i)
        for (int j = 0; j < nc; ++j) {
            const int r = R[i], c = K[j];
            double cc[2];
            int m = 0;
            for (fftwf_complex* v : {va, vb})
                cc[m++] =
                    (w1d(r) * (w2d(c) * full(v, r, c) + std::conj(w2d(c)) * full(v, r, (W - c) % W))).real();
            C[i][j] = std::abs(cc[1]) > std::abs(cc[0]) ? cc[1] : cc[0];  // ties keep a
        }
    // C at (row index, column index) of the quartet, or 0 for the negated zero index.
    auto at = [&](int r, int c) -> double {
        if (r == H || c == W) return 0.0;
        const int i = r == R[0] ? 0 : 1, j = c == K[0] ? 0 : 1;
        return C[i][j];
    };
    for (int i = 0; i < nr; ++i) {
        const int r = R[i], c = K[0], mr = r == 0 ? H : H - r, mc = c == 0 ? W : W - c;
        const cd val = std::conj(w1d(r) * w2d(c)) * cd(at(r, c) - at(mr, mc), -(at(r, mc) + at(mr, c)));
        spec(va, r)[c] = cf(val);
    }
}

FftFuser::FftFuser(cv::Size size, const FftFusionOptions& options)
    : size_(size), impl_(std::make_unique<Impl>()) {
    CV_Assert(size.width > 0 && size.height > 0);
    initFftw();
    Impl& m = *impl_;
    m.H = size.height, m.W = size.width, m.Wc = m.W / 2 + 1;
    m.threads = std::max(1, options.threads);
    m.p = splitPrime(m.H);
    m.N2 = m.H / m.p;
    const size_t n = static_cast<size_t>(m.W) * static_cast<size_t>(m.H);
    const size_t nc = static_cast<size_t>(m.Wc) * static_cast<size_t>(m.H);
    m.ra = fftwf_alloc_real(n);
    m.rb = fftwf_alloc_real(n);
    m.va = fftwf_alloc_complex(nc);
    m.vb = fftwf_alloc_complex(nc);
    CV_Assert(m.ra && m.rb && m.va && m.vb);

    fftwf_plan_with_nthreads(m.threads);
    // Some problems have no plan without buffering (a real transform of odd prime length, e.g. a
    // 101-pixel row): those are planned with it (and may allocate per call; the engine's bands
    // are 384 wide with 5-smooth heights, tests/alloc).
    const unsigned flags = flagsOf(options.effort);
    auto plan = [flags](auto make) {
        fftwf_plan pl = make(flags);
        return pl || !(flags & FFTW_NO_BUFFERING) ? pl : make(flags & ~FFTW_NO_BUFFERING);
    };
    m.rowsForward = plan([&](unsigned f) {
        return fftwf_plan_many_dft_r2c(1, &m.W, m.H, m.ra, nullptr, 1, m.W, m.va, nullptr, 1, m.Wc, f);
    });
    m.rowsInverse = plan([&](unsigned f) {
        return fftwf_plan_many_dft_c2r(1, &m.W, m.H, m.va, nullptr, 1, m.Wc, m.ra, nullptr, 1, m.W, f);
    });
    // N2-point DFTs down the columns of each of the p blocks of N2 rows (p = 1: all H rows).
    fftwf_iodim dim{m.N2, m.Wc, m.Wc};
    fftwf_iodim loops[2] = {{m.p, m.N2 * m.Wc, m.N2 * m.Wc}, {m.Wc, 1, 1}};
    m.colsForward =
        plan([&](unsigned f) { return fftwf_plan_guru_dft(1, &dim, 2, loops, m.va, m.va, FFTW_FORWARD, f); });
    m.colsInverse = plan(
        [&](unsigned f) { return fftwf_plan_guru_dft(1, &dim, 2, loops, m.va, m.va, FFTW_BACKWARD, f); });
    CV_Assert(m.rowsForward && m.rowsInverse && m.colsForward && m.colsInverse);

    m.rowOf.resize(static_cast<size_t>(m.H));
    for (int k = 0; k < m.H; ++k) m.rowOf[static_cast<size_t>(k)] = m.N2 * (k % m.p) + k / m.p;
    m.srcRow.resize(static_cast<size_t>(m.H));
    for (int i = 0; i < m.H; ++i) m.srcRow[static_cast<size_t>(i)] = makhoulSource(i, m.H);
    m.w1.resize(static_cast<size_t>(m.H));
    m.w2.resize(static_cast<size_t>(m.W));
    for (int k = 0; k < m.H; ++k)
        m.w1[static_cast<size_t>(k)] = cf(std::polar(1.0, -std::numbers::pi * k / (2.0 * m.H)));
    for (int k = 0; k < m.W; ++k)
        m.w2[static_cast<size_t>(k)] = cf(std::polar(1.0, -std::numbers::pi * k / (2.0 * m.W)));
    if (m.p > 1) {
        m.twiddle.resize(static_cast<size_t>(m.N2) * m.p);
        for (int n2 = 0; n2 < m.N2; ++n2)
            for (int k = 0; k < m.p; ++k)
                m.twiddle[static_cast<size_t>(n2) * m.p + k] =
                    cf(std::polar(1.0, -2.0 * std::numbers::pi * ((static_cast<long>(n2) * k) % m.H) / m.H));
        m.cosT.resize(static_cast<size_t>(m.p));
        m.sinT.resize(static_cast<size_t>(m.p));
        for (int k = 0; k < m.p; ++k) {
            m.cosT[static_cast<size_t>(k)] = static_cast<float>(std::cos(2.0 * std::numbers::pi * k / m.p));
            m.sinT[static_cast<size_t>(k)] = static_cast<float>(std::sin(2.0 * std::numbers::pi * k / m.p));
        }
    }
}

FftFuser::~FftFuser() = default;

std::string FftFuser::fuse(const cv::Mat& a, const cv::Mat& b, cv::Mat& fused) {
    if (a.type() != CV_32F || b.type() != CV_32F) return "FFT fusion needs single-channel float images";
    if (a.size() != size_ || b.size() != size_) return "FFT fusion: image size differs from the fuser's";
    Impl& m = *impl_;
    const int W = m.W, H = m.H;
    // Reorder both inputs (Makhoul) into the FFT buffers.
    forStripes(H, m.threads, [&](int y0, int y1) {
        for (int y = y0; y < y1; ++y) {
            const float* sa = a.ptr<float>(m.srcRow[static_cast<size_t>(y)]);
            const float* sb = b.ptr<float>(m.srcRow[static_cast<size_t>(y)]);
            reorderRow(sa, m.ra + static_cast<size_t>(y) * W, W);
            reorderRow(sb, m.rb + static_cast<size_t>(y) * W, W);
        }
    });
    fftwf_execute_dft_r2c(m.rowsForward, m.ra, m.va);
    fftwf_execute_dft_r2c(m.rowsForward, m.rb, m.vb);
    m.forwardColumns(m.va);
    m.forwardColumns(m.vb);
    // Per DCT coefficient keep the larger magnitude with its sign (ties keep a), rewritten as
    // the spectrum of the fused reordered image.
    const int lastRow = (H - 1) / 2;  // rows 1 .. lastRow pair with H-1 .. H-lastRow
    forStripes(lastRow, m.threads, [&](int r0, int r1) {
        for (int k1 = r0 + 1; k1 <= r1; ++k1) {
            m.selectInterior(k1);
            m.selectEdge(k1, 0);
            if (W % 2 == 0) m.selectEdge(k1, W / 2);
        }
    });
    for (int k2 = 0; k2 <= W / 2; ++k2) {
        m.selectEdge(0, k2);
        if (H % 2 == 0) m.selectEdge(H / 2, k2);
    }
    m.inverseColumns(m.va);
    fftwf_execute_dft_c2r(m.rowsInverse, m.va, m.ra);
    // The forward C is half FFTW's REDFT10, the inverse formulas give twice the spectrum, and the
    // unnormalised DFT pair multiplies by H W: 2 H W in all.
    const float scale = 1.0f / (2.0f * static_cast<float>(W) * static_cast<float>(H));
    fused.create(size_, CV_32F);
    forStripes(H, m.threads, [&](int y0, int y1) {
        for (int y = y0; y < y1; ++y) {
            unreorderRow(m.ra + static_cast<size_t>(y) * W,
                         fused.ptr<float>(m.srcRow[static_cast<size_t>(y)]), W, scale);
        }
    });
    return {};
}

std::string exportFftWisdom() {
    initFftw();
    char* s = fftwf_export_wisdom_to_string();
    if (!s) return {};
    std::string out(s);
    std::free(s);  // the FFTW manual: "deallocated by the caller" with free()
    return out;
}

bool importFftWisdom(const std::string& wisdom) {
    initFftw();
    return fftwf_import_wisdom_from_string(wisdom.c_str()) != 0;
}

}  // namespace hotgauge::fusion
