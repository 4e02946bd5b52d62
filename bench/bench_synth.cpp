// Benchmark of the synthetic renderer: milliseconds per 2704x1520 camera pair against the
// 1000 ms target, and the speed-up over the same render on one thread (baseline, same run).
#include <chrono>
#include <cstdio>
#include <opencv2/core.hpp>

#include "core/synth/renderer.h"

namespace {

using Clock = std::chrono::steady_clock;

double msPerPair(hotgauge::synth::Renderer& r, const hotgauge::SceneSpec& spec, int pairs) {
    using hotgauge::Side;
    const auto left = hotgauge::synth::frameSchedule(spec, Side::Left);
    const auto right = hotgauge::synth::frameSchedule(spec, Side::Right);
    const auto t0 = Clock::now();
    for (int k = 0; k < pairs; ++k) {
        const cv::Mat a = r.frame(Side::Left, left[k % left.size()]);
        const cv::Mat b = r.frame(Side::Right, right[k % right.size()]);
        if (a.empty() || b.empty()) std::fprintf(stderr, "empty frame\n");
    }
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count() / pairs;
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
    const double ms = msPerPair(r, spec, 6);
    cv::setNumThreads(1);
    const double baseMs = msPerPair(r, spec, 2);
    cv::setNumThreads(threads);
    std::printf("synth: first pair incl. ray tables %.0f ms\n", tablesMs);
    std::printf("synth: %.1f ms per 2704x1520 pair with %d threads (target 1000 ms: %s)\n", ms, threads,
                ms < 1000.0 ? "met" : "MISSED");
    std::printf("synth: baseline 1 thread %.1f ms per pair; ratio baseline/parallel %.2f\n", baseMs, baseMs / ms);
    std::printf("synth: supersampled pixels in the last image %lld\n", static_cast<long long>(r.supersampledPixels()));
    return 0;
}
