// Benchmark of the fusion study at full frame (2704x1520): FFT fusion (DCT form, FFTW) against
// its target, the paper's MATLAB figure and a naive cv::dft baseline run here (the engine's
// testsupport::fuseFftReference: complex-free CCS DFT of the mirrored images); DWT fusion; all metrics, FMI
// against the definition evaluated cell by cell.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <functional>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "core/fusion/fft_fusion.h"
#include "study/dwt_fusion.h"
#include "study/fmi_kernel.h"
#include "study/metrics.h"
#include "tests/support/fft_fusion_reference.h"

namespace {

using Clock = std::chrono::steady_clock;
using namespace hotgauge;

// Median wall time of `runs` calls after one warm-up call.
double medianMs(int runs, const std::function<void()>& f) {
    f();
    std::vector<double> t;
    for (int i = 0; i < runs; ++i) {
        const auto t0 = Clock::now();
        f();
        t.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    }
    std::sort(t.begin(), t.end());
    return t[t.size() / 2];
}

// A registered pair: a bright bar across the frame, the right view blurrier, both noisy.
void makePair(cv::Size size, cv::Mat& a, cv::Mat& b) {
    a = cv::Mat(size, CV_32F, cv::Scalar(18));
    cv::rectangle(a, cv::Rect(0, size.height * 2 / 5, size.width, size.height / 5), cv::Scalar(210),
                  cv::FILLED);
    cv::GaussianBlur(a, b, cv::Size(0, 0), 3.0);
    cv::GaussianBlur(a, a, cv::Size(0, 0), 1.2);
    cv::Mat n(size, CV_32F);
    cv::RNG rng(11);
    rng.fill(n, cv::RNG::NORMAL, 0, 3);
    a += n;
    rng.fill(n, cv::RNG::NORMAL, 0, 3);
    b += n;
}

// The machine is shared: the load average goes next to the figures it affects.
std::string loadAverage() {
    std::ifstream in("/proc/loadavg");
    std::string one, five, fifteen;
    in >> one >> five >> fifteen;
    return in ? one + " " + five + " " + fifteen : "unknown";
}

void line(const char* what, double ms, double targetMs, double paperMs) {
    std::printf("  %-34s %8.1f ms   target <= %5.0f ms %s   paper %6.0f ms (x%.0f)\n", what, ms, targetMs,
                ms <= targetMs ? "[met]   " : "[MISSED]", paperMs, paperMs / ms);
}

// The baseline for FMI: the definition in its plainest form, every cell of Nelsen's joint PDF
// summed with std::log2 (l^2 = 81 logarithms per window pair), scalar, one thread; the same
// transcription as the tests' reference (tests/core/test_fusion_metrics.cpp), allocation-free.
double referenceWindow(const int* xs, const int* xf) {
    constexpr int l = 9;
    if (std::equal(xs, xs + l, xf)) return 1.0;
    auto norm = [](const int* v, double* o) {
        const int mn = *std::min_element(v, v + l), mx = *std::max_element(v, v + l);
        double s = 0;
        for (int i = 0; i < l; ++i) o[i] = mx == mn ? 1.0 : double(v[i] - mn) / (mx - mn), s += o[i];
        for (int i = 0; i < l; ++i) o[i] /= s;
    };
    double a[l], f[l], A[l], F[l];
    norm(xs, a), norm(xf, f);
    double ca = 0, cf = 0, num = 0, saa = 0, sff = 0;
    for (int i = 0; i < l; ++i) {
        ca += a[i], cf += f[i], A[i] = ca, F[i] = cf;
        const double u = a[i] - 1.0 / l, v = f[i] - 1.0 / l;
        num += u * v, saa += u * u, sff += v * v;
    }
    const double c = num == 0 ? 0 : num / std::sqrt(saa * sff);
    auto sdOf = [](const double* p) {
        double e = 0, e2 = 0;
        for (int i = 0; i < l; ++i) e += (i + 1) * p[i], e2 += (i + 1.0) * (i + 1.0) * p[i];
        return std::sqrt(std::max(0.0, e2 - e * e));
    };
    const double sa = sdOf(a), sf = sdOf(f);
    const bool upper = c >= 0;
    auto bound = [upper](double x, double y) { return upper ? std::min(x, y) : std::max(x + y - 1.0, 0.0); };
    double mix = 0;
    if (!(upper && c == 0) && sa > 1e-12 && sf > 1e-12) {
        double cov = 0;
        for (int i = 0; i < l; ++i)
            for (int j = 0; j < l; ++j) cov += bound(F[i], A[j]) - F[i] * A[j];
        mix = c / (cov / (sf * sa));
    }
    double h = 0, ha = 0, hf = 0;
    for (int i = 0; i < l; ++i)
        for (int j = 0; j < l; ++j) {
            const double Fm = i ? F[i - 1] : 0, Am = j ? A[j - 1] : 0;
            const double mass = bound(F[i], A[j]) - bound(Fm, A[j]) - bound(F[i], Am) + bound(Fm, Am);
            const double p = mix * mass + (1 - mix) * f[i] * a[j];
            if (std::abs(p) > 1e-300) h -= p * std::log2(std::abs(p));
        }
    for (int i = 0; i < l; ++i) {
        if (a[i] > 0) ha -= a[i] * std::log2(a[i]);
        if (f[i] > 0) hf -= f[i] * std::log2(f[i]);
    }
    const double mi = ha + hf - h;
    return std::abs(mi) < 1e-300 ? 0.0 : 2 * mi / (ha + hf);
}

// Pixel FMI over the whole windows centred on rows [r0, r1): sum and count.
void referenceFmi(const cv::Mat& a, const cv::Mat& b, const cv::Mat& f, int r0, int r1, double& sum,
                  long& n) {
    sum = 0, n = 0;
    for (int p = std::max(r0, 1); p < std::min(r1, a.rows - 1); ++p)
        for (int q = 1; q + 1 < a.cols; ++q) {
            int wa[9], wb[9], wf[9], k = 0;
            for (int dc = -1; dc <= 1; ++dc)
                for (int dr = -1; dr <= 1; ++dr, ++k) {
                    wa[k] = a.at<std::uint8_t>(p + dr, q + dc);
                    wb[k] = b.at<std::uint8_t>(p + dr, q + dc);
                    wf[k] = f.at<std::uint8_t>(p + dr, q + dc);
                }
            sum += 0.5 * (referenceWindow(wa, wf) + referenceWindow(wb, wf));
            ++n;
        }
}

}  // namespace

int main() {
    const cv::Size size(2704, 1520);
    cv::Mat a, b, fused;
    makePair(size, a, b);
    std::printf(
        "fusion bench, %dx%d, %d hardware threads (paper: MATLAB on an 8-core i7-9700K), load average %s\n",
        size.width, size.height, cv::getNumberOfCPUs(), loadAverage().c_str());

    // ---- FFT fusion.
    const auto p0 = Clock::now();
    fusion::FftFuser fft(size, {2, fusion::FftPlanEffort::Measure});
    const double planMs = std::chrono::duration<double, std::milli>(Clock::now() - p0).count();
    const double fftMs = medianMs(9, [&] { (void)fft.fuse(a, b, fused); });
    fusion::FftFuser fft1(size, {1, fusion::FftPlanEffort::Measure});
    const double fft1Ms = medianMs(5, [&] { (void)fft1.fuse(a, b, fused); });
    const double cvMs = medianMs(3, [&] { testsupport::fuseFftReference(a, b, fused); });
    const std::string wisdom = fusion::exportFftWisdom();
    const auto w0 = Clock::now();
    (void)fusion::importFftWisdom(wisdom);
    fusion::FftFuser again(size, {2, fusion::FftPlanEffort::Measure});
    const double replanMs = std::chrono::duration<double, std::milli>(Clock::now() - w0).count();
    std::printf("\nFFT fusion of a registered pair (mirrored extension, per-frequency larger magnitude)\n");
    line("DCT via FFTW real FFT, 2 threads", fftMs, 45, 1826);
    line("DCT via FFTW real FFT, 1 thread", fft1Ms, 45, 1826);
    line("baseline cv::dft (testsupport::fuseFftReference)", cvMs, 45, 1826);
    std::printf("  speed-up over the cv::dft baseline: x%.2f (2 threads), x%.2f (1 thread)\n", cvMs / fftMs,
                cvMs / fft1Ms);
    std::printf(
        "  planning: %.0f ms with FFTW_MEASURE from scratch, %.1f ms with the wisdom imported (%zu bytes)\n",
        planMs, replanMs, wisdom.size());

    // ---- DWT fusion.
    std::printf("\nDWT fusion, 3 levels, symmetric extension\n");
    const double paperDwt[3] = {0, 0, 7158};
    const char* names[3] = {"DWT2 (db1)", "DWT4 (db2)", "DWT16 (db8)"};
    const fusion::Wavelet ws[3] = {fusion::Wavelet::Db1, fusion::Wavelet::Db2, fusion::Wavelet::Db8};
    for (int i = 0; i < 3; ++i) {
        fusion::DwtFusionOptions o;
        o.wavelet = ws[i];
        fusion::DwtFuser dwt(size, o);
        const double ms = medianMs(5, [&] { (void)dwt.fuse(a, b, fused); });
        if (i == 2)
            line(names[i], ms, 60, paperDwt[i]);
        else
            std::printf("  %-34s %8.1f ms   (no target; the paper's DWT2/DWT4 times are not at hand)\n",
                        names[i], ms);
    }

    // ---- Metrics.
    std::printf("\nmetrics of one fused 2.7K frame against its two sources (target: all <= 150 ms)\n");
    cv::Mat a8, b8, f8;
    fusion::toMetricImage(a, a8);
    fusion::toMetricImage(b, b8);
    fusion::toMetricImage(fused, f8);
    double total = 0, lastMs = 0;
    auto metric = [&](const char* name, const std::function<double()>& f) {
        double v = 0;
        const double ms = medianMs(3, [&] { v = f(); });
        total += ms, lastMs = ms;
        std::printf("  %-4s %10.4f   %7.1f ms\n", name, v, ms);
    };
    metric("EN", [&] { return fusion::entropyBits(f8); });
    metric("SD", [&] { return fusion::standardDeviation(f8); });
    metric("SF", [&] { return fusion::spatialFrequency(f8); });
    metric("AG", [&] { return fusion::averageGradient(f8); });
    metric("MI", [&] { return fusion::mutualInformation(a8, b8, f8); });
    double fmiValue = 0;
    metric("FMI", [&] { return fmiValue = fusion::featureMutualInformation(a8, b8, f8); });
    const double fmiMs = lastMs;
    metric("SCD", [&] { return fusion::sumOfCorrelationDifferences(a8, b8, f8); });
    std::printf("  %-34s %8.1f ms   target <= %5.0f ms %s\n", "all metrics", total, 150.0,
                total <= 150 ? "[met]" : "[MISSED]");
    // FMI is nearly all of it and splits evenly over rows: its 1-thread time, halved, is what two
    // free cores give. On this shared VM the second core is often partly taken, and the 2-thread
    // figure above then lies above that (docs/fusion.md, "Speed").
    const int threads = cv::getNumThreads();
    cv::setNumThreads(1);
    const double fmi1Ms = medianMs(3, [&] { (void)fusion::featureMutualInformation(a8, b8, f8); });
    cv::setNumThreads(threads);
    std::printf(
        "  FMI with 1 thread %.1f ms: half of it %.1f ms (2 threads above: %.1f ms, x%.2f of the half)\n",
        fmi1Ms, fmi1Ms / 2, fmiMs, fmiMs / (fmi1Ms / 2));
    // Baseline: FMI by the definition (cell by cell), on a band of rows, scaled to the frame.
    const int bandRows = size.height / 16;
    double refSum = 0, mineOnBand = 0;
    long refN = 0;
    const auto r0 = Clock::now();
    const int band0 =
        size.height / 2 - bandRows / 2;  // windows centred on rows band0 .. band0 + bandRows - 1
    referenceFmi(a8, b8, f8, band0, band0 + bandRows, refSum, refN);
    const double refMs = std::chrono::duration<double, std::milli>(Clock::now() - r0).count() *
                         static_cast<double>(size.height - 2) / static_cast<double>(refN / (size.width - 2));
    {
        const cv::Rect band(0, band0 - 1, size.width, bandRows + 2);
        mineOnBand = fusion::featureMutualInformation(a8(band), b8(band), f8(band));
    }
    std::printf(
        "  baseline FMI, the definition cell by cell (std::log2, 1 thread; %d rows timed, scaled to the "
        "frame): %.0f ms; FMI x%.0f faster, all metrics x%.0f\n",
        bandRows, refMs, refMs / fmiMs, (refMs + total - fmiMs) / total);
    std::printf("  on those rows: reference FMI %.12f, ours %.12f\n", refSum / static_cast<double>(refN),
                mineOnBand);
    // FMI's kernel is built per instruction set and the widest the CPU has is used: how a PC
    // without AVX-512 (or without AVX2) would fare, with the same threads.
    std::printf("  FMI by kernel build (used: %s):", fusion::detail::fmiKernel().isa);
    for (const fusion::detail::FmiKernel& k : fusion::detail::fmiKernels()) {
        if (!k.runsHere()) {
            std::printf("  %s not on this CPU;", k.isa);
            continue;
        }
        double v = 0;
        const double ms = medianMs(1, [&] {
            v = fusion::detail::featureMutualInformationWith(k, a8, b8, f8, fusion::FmiFeature::Pixels, 3);
        });
        // The builds differ only in their logarithm's last bits (docs/fusion.md): 1e-13 is what
        // the tests hold them to.
        const double diff = v - fmiValue;
        if (std::abs(diff) <= 1e-13)
            std::printf("  %s (%d lanes) %.1f ms, value %+.0e;", k.isa, k.lanes, ms, diff);
        else
            std::printf("  %s (%d lanes) %.1f ms, ANOTHER VALUE %.15f;", k.isa, k.lanes, ms, v);
    }
    std::printf("\n");
    std::printf("load average at the end: %s\n", loadAverage().c_str());
    return 0;
}
