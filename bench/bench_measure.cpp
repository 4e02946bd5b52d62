// Speed of one pair measurement on ONE core (cv::setNumThreads(1)), 2704x1520 frames in memory.
// Baseline in the same process: the same engine built per pair (virtual boards in exact mode
// re-projected and their homographies re-estimated for every frame, as a naive gauge would).
//
//   bench_measure [--pairs N]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <opencv2/core.hpp>

#include "tests/core/measure_synth_harness.h"

using namespace hotgauge;

int main(int argc, char** argv) {
    int pairs = 20;
    for (int i = 1; i < argc; ++i) {
        if (!std::strcmp(argv[i], "--pairs") && i + 1 < argc)
            pairs = std::max(1, std::atoi(argv[++i]));
        else {
            std::fprintf(stderr, "usage: bench_measure [--pairs N]\n");
            return 64;
        }
    }
    SceneSpec spec;  // the default station: 2704x1520, 190 mm bar
    synth::Renderer renderer(spec);
    measuretest::IntrinsicsCache cache;
    const calib::ShotCalibration sc = measuretest::calibrateRendered(spec, renderer, &cache);
    if (!sc.ok()) {
        std::fprintf(stderr, "calibration failed: %s\n", sc.error.c_str());
        return 1;
    }
    const cv::Mat left = renderer.frame(Side::Left, synth::frameSchedule(spec, Side::Left)[0]);
    const cv::Mat right = renderer.frame(Side::Right, synth::frameSchedule(spec, Side::Right)[0]);
    cv::setNumThreads(1);
    const measure::MeasureOptions options;
    using Clock = std::chrono::steady_clock;
    auto msSince = [](Clock::time_point t) {
        return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
    };

    const measure::MeasurementEngine engine(sc.calibration, options);
    measure::TrackState track;
    measure::Measurement m = engine.measure(left, right, track);  // warm-up (tables, allocations)
    const auto t0 = Clock::now();
    for (int i = 0; i < pairs; ++i) m = engine.measure(left, right, track);
    const double ms = msSince(t0) / pairs;

    const auto t1 = Clock::now();
    int baseValid = 0;
    for (int i = 0; i < pairs; ++i) {
        const measure::MeasurementEngine perFrame(sc.calibration, options);
        measure::TrackState fresh;
        baseValid += perFrame.measure(left, right, fresh).valid;
    }
    const double baseMs = msSince(t1) / pairs;

    std::printf("measure one 2704x1520 pair, 1 thread, %d pairs: %.1f ms per pair (target 20 ms)%s\n", pairs,
                ms, ms <= 20.0 ? "" : "  ABOVE TARGET");
    std::printf(
        "baseline (engine and exact virtual boards rebuilt per pair): %.1f ms per pair; ratio %.2fx\n",
        baseMs, baseMs / ms);
    std::printf("result: %s, diameter %.3f mm (valid in baseline %d/%d)\n",
                m.valid ? "valid" : m.invalidReason.c_str(), m.diameterMm, baseValid, pairs);
    return 0;
}
