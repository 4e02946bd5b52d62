// Benchmark of the synthetic renderer: milliseconds per 2704x1520 camera pair against the
// 1000 ms target, and the speed-up over the same render on one thread (baseline, same run).
#include <chrono>
#include <cstdio>
#include <ctime>
#include <opencv2/core.hpp>

#include "core/synth/renderer.h"

namespace {

using Clock = std::chrono::steady_clock;

struct Timing {
    double wallMs = 0;  // per pair
    double cpuMs = 0;   // process CPU time per pair (all threads): independent of other load
};

Timing msPerPair(hotgauge::synth::Renderer& r, const hotgauge::SceneSpec& spec, int pairs) {
    using hotgauge::Side;
    const auto left = hotgauge::synth::frameSchedule(spec, Side::Left);
    const auto right = hotgauge::synth::frameSchedule(spec, Side::Right);
    const auto t0 = Clock::now();
    const std::clock_t c0 = std::clock();
    for (int k = 0; k < pairs; ++k) {
        const cv::Mat a = r.frame(Side::Left, left[k % left.size()]);
        const cv::Mat b = r.frame(Side::Right, right[k % right.size()]);
        if (a.empty() || b.empty()) std::fprintf(stderr, "empty frame\n");
    }
    Timing t;
    t.wallMs = std::chrono::duration<double, std::milli>(Clock::now() - t0).count() / pairs;
    t.cpuMs = 1000.0 * static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC / pairs;
    return t;
}

}  // namespace

int main() {
    hotgauge::SceneSpec spec;  // the demo station: 2704 x 1520, texture, limb darkening, glow, noise
    spec.steam.blobsPerFrame = 4;
    spec.bar.speedMmPerS = 2000.0;
    hotgauge::synth::Renderer r(spec);
    const auto tables0 = Clock::now();
    (void)msPerPair(r, spec, 1);  // builds the ray tables (once per renderer) and warms up
    const double tablesMs = std::chrono::duration<double, std::milli>(Clock::now() - tables0).count();
    const int threads = cv::getNumThreads();
    const Timing par = msPerPair(r, spec, 6);
    cv::setNumThreads(1);
    const Timing base = msPerPair(r, spec, 3);
    cv::setNumThreads(threads);
    std::printf("synth: first pair incl. ray tables %.0f ms\n", tablesMs);
    std::printf(
        "synth: %.1f ms per 2704x1520 pair with %d threads (target 1000 ms: %s); CPU %.1f ms per pair\n",
        par.wallMs, threads, par.wallMs < 1000.0 ? "met" : "MISSED", par.cpuMs);
    std::printf("synth: baseline 1 thread %.1f ms per pair (CPU %.1f ms); ratio baseline/parallel %.2f\n",
                base.wallMs, base.cpuMs, base.wallMs / par.wallMs);
    std::printf("synth: supersampled pixels in the last image %lld\n",
                static_cast<long long>(r.supersampledPixels()));
    return 0;
}
