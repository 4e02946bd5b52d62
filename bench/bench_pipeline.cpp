// Benchmark of the daemon's pipeline on this machine, frames preloaded in memory (decoding not
// counted), each figure beside its target and a ratio against the single-threaded measurement
// loop run in the same process:
//   1. sustained pairs per second (replay as fast as measured), 2704x1520 and 1920x1080;
//   2. latency capture -> published, p99, with the cameras at 30 pairs per second;
//   2b. at 60 pairs/s, latency capture -> PLC registers against capture -> complete CSV row (what
//       the registers waited for when they were published behind the planar branch), and with
//       measurement.planar_mode off;
//   3. twice the sustainable rate: drops equal offered minus measured, latency bounded, queues bounded;
//   4. resident memory over a run after warm-up (--rss-minutes, 10 for the figure).
//
//   bench_pipeline [--seconds S] [--rss-minutes M]
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <string>
#include <thread>

#include "core/measure/pairing.h"
#include "core/synth/rendered_calibration.h"
#include "core/synth/renderer.h"
#include "core/synth/scene.h"
#include "io/recording.h"
#include "io/replay_source.h"
#include "pipeline/memory.h"
#include "pipeline/pipeline.h"
#include "pipeline/sinks.h"

// ---- heap allocations per thread (tests/support/heap_hooks.h), counted by thread id.
#include "tests/support/heap_hooks.h"
namespace {
constexpr int kTidSlots = 4096;
std::atomic<std::uint64_t> gAllocations[kTidSlots];
std::atomic<bool> gCounting{false};
}  // namespace
void hotgauge::testsupport::onHeapAllocation() {
    if (gCounting.load(std::memory_order_relaxed))
        gAllocations[static_cast<unsigned>(::gettid()) % kTidSlots].fetch_add(1, std::memory_order_relaxed);
}

using namespace hotgauge;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

double rssMiB() { return pipeline::memoryFigures().rss; }

// Heap allocations per published pair by each of the pipeline's threads (named hg-*), counted
// while the run was measured; the bench's own sampling thread is left out.
void printAllocationsPerPair(std::int64_t pairs) {
    std::string line;
    double total = 0;
    for (const auto& e : fs::directory_iterator("/proc/self/task")) {
        const int tid = std::atoi(e.path().filename().c_str());
        std::ifstream in(e.path() / "comm");
        std::string name;
        std::getline(in, name);
        if (name.rfind("hg-", 0) != 0) continue;
        const double perPair =
            static_cast<double>(gAllocations[static_cast<unsigned>(tid) % kTidSlots].load()) /
            static_cast<double>(std::max<std::int64_t>(pairs, 1));
        total += perPair;
        char buf[64];
        std::snprintf(buf, sizeof buf, "%s%s %.1f", line.empty() ? "" : ", ", name.c_str() + 3, perPair);
        line += buf;
    }
    std::printf("   heap allocations per pair: %.1f (target 0) — by stage thread: %s\n", total, line.c_str());
}

void printMemoryLine(double minutes) {
    const pipeline::MemoryFigures m = pipeline::memoryFigures();
    std::printf(
        "   %5.1f min: RSS %.2f MiB (anonymous %.2f); malloc in use %.2f, heaps hold %.2f, mmap'd %.2f\n",
        minutes, m.rss, m.rssAnon, m.heapInUse, m.heapHeld, m.heapMmapped);
    std::fflush(stdout);
}

struct Station {
    SceneSpec spec;
    std::shared_ptr<const measure::MeasurementEngine> engine;
    std::shared_ptr<const measure::MeasurementEngine> trueOnly;  // measurement.planar_mode off
    std::vector<cv::Mat> frames[2];                              // one pair per index
    std::string dir;
};

// Renders `count` pairs of the default scene at w x h, calibrates (true intrinsics: the bench is
// about speed) and keeps the frames.
Station makeStation(int w, int h, int count, const std::string& dir) {
    Station st;
    synth::resizeCameras(st.spec, w, h);
    st.spec.timing.frames = count;
    st.spec.timing.dropProbability = 0;
    st.dir = dir;
    synth::Renderer r(st.spec);
    for (Side side : {Side::Left, Side::Right})
        for (const synth::FrameTime& f : synth::frameSchedule(st.spec, side))
            st.frames[sideIndex(side)].push_back(r.frame(side, f));
    const std::optional<Intrinsics> given[2] = {r.camera(Side::Left).intrinsics,
                                                r.camera(Side::Right).intrinsics};
    const calib::ShotCalibration sc = synth::calibrateRenderedStation(r, given);
    if (!sc.ok()) {
        std::fprintf(stderr, "calibration failed: %s\n", sc.error.c_str());
        std::exit(1);
    }
    st.engine = std::make_shared<const measure::MeasurementEngine>(sc.calibration, measure::MeasureOptions{});
    measure::MeasureOptions off;
    off.planar = measure::PlanarMode::Off;
    st.trueOnly = std::make_shared<const measure::MeasurementEngine>(sc.calibration, off);
    return st;
}

// The station's frames as a recording stamped at fps (right 4 ms after left).
std::string writeRecording(const Station& st, double fps, const std::string& name) {
    const std::string d = st.dir + "/" + name;
    fs::remove_all(d);
    io::RecordingWriter w;
    if (std::string e = w.open(d); !e.empty()) std::fprintf(stderr, "%s\n", e.c_str()), std::exit(1);
    for (int k = 0; k < 2; ++k)
        for (size_t i = 0; i < st.frames[k].size(); ++i) {
            const std::int64_t ns = 1'000'000'000 + static_cast<std::int64_t>(i * 1e9 / fps) + k * 4'000'000;
            if (std::string e = w.writeFrame(k == 0 ? Side::Left : Side::Right,
                                             {static_cast<std::int64_t>(i), ns}, st.frames[k][i]);
                !e.empty())
                std::fprintf(stderr, "%s\n", e.c_str()), std::exit(1);
        }
    if (std::string e = w.finish({}); !e.empty()) std::fprintf(stderr, "%s\n", e.c_str()), std::exit(1);
    return d;
}

double singleThreadPairsPerSecond(const Station& st, double seconds) {
    measure::TrackState track;
    (void)st.engine->measure(st.frames[0][0], st.frames[1][0], track);
    const auto t0 = Clock::now();
    int n = 0;
    while (std::chrono::duration<double>(Clock::now() - t0).count() < seconds) {
        const size_t i = static_cast<size_t>(n) % st.frames[0].size();
        (void)st.engine->measure(st.frames[0][i], st.frames[1][i], track);
        ++n;
    }
    return n / std::chrono::duration<double>(Clock::now() - t0).count();
}

struct RunResult {
    double pairsPerSecond = 0;
    pipeline::PipelineStats stats;
    std::int64_t offered[2] = {0, 0};
    size_t maxQueue = 0;
    double rssStartMiB = 0, rssEndMiB = 0, rssMinMiB = 1e30, rssMaxMiB = 0;
};

// Runs the pipeline on a looping replay for `seconds` after `warmupS`.
RunResult runPipeline(const Station& st, const std::string& rec, bool maxPace, double warmupS, double seconds,
                      bool sampleRss = false, bool planar = true) {
    io::ReplayOptions ro;
    ro.dir = rec;
    ro.loop = true;
    ro.maxPace = maxPace;
    ro.preload = true;
    std::array<io::FrameSourcePtr, 2> src;
    if (std::string e = io::openReplay(ro, src[0], src[1]); !e.empty())
        std::fprintf(stderr, "%s\n", e.c_str()), std::exit(1);
    pipeline::LatestMeasurement latest;
    pipeline::Pipeline pipe(planar ? st.engine : st.trueOnly, std::move(src), pipeline::PipelineOptions{},
                            {&latest});
    pipe.start();
    std::this_thread::sleep_for(std::chrono::duration<double>(warmupS));
    RunResult r;
    const pipeline::PipelineStats s0 = pipe.stats();
    r.rssStartMiB = rssMiB();
    if (sampleRss) {
        printMemoryLine(0);
        for (auto& a : gAllocations) a.store(0);
        gCounting = true;
    }
    const auto t0 = Clock::now();
    int minutesPrinted = 0;
    while (std::chrono::duration<double>(Clock::now() - t0).count() < seconds) {
        std::this_thread::sleep_for(std::chrono::milliseconds(sampleRss ? 1000 : 100));
        const pipeline::PipelineStats s = pipe.stats();
        for (size_t q : s.queueDepth) r.maxQueue = std::max(r.maxQueue, q);
        if (sampleRss) {
            const double m = rssMiB();
            r.rssMinMiB = std::min(r.rssMinMiB, m), r.rssMaxMiB = std::max(r.rssMaxMiB, m);
            const double minutes = std::chrono::duration<double>(Clock::now() - t0).count() / 60.0;
            if (minutes >= minutesPrinted + 1) printMemoryLine(++minutesPrinted);
        }
    }
    const double elapsed = std::chrono::duration<double>(Clock::now() - t0).count();
    gCounting = false;
    r.stats = pipe.stats();
    r.rssEndMiB = rssMiB();
    if (sampleRss) printAllocationsPerPair(r.stats.published - s0.published);
    pipe.stop();
    r.stats = pipe.stats();
    r.pairsPerSecond = static_cast<double>(r.stats.published - s0.published) / elapsed;
    return r;
}

void printVerdict(const char* what, double value, const char* unit, double target, bool higherIsBetter,
                  double baseline, const char* baselineName) {
    const bool met = higherIsBetter ? value >= target : value <= target;
    std::printf("%-48s %9.1f %-8s target %s %6.1f  -> %-6s | %s %.1f, ratio %.2fx\n", what, value, unit,
                higherIsBetter ? ">=" : "<=", target, met ? "met" : "MISSED", baselineName, baseline,
                higherIsBetter ? value / baseline : baseline / value);
}

}  // namespace

int main(int argc, char** argv) {
    double seconds = 10, rssMinutes = 0.5;
    for (int i = 1; i < argc; ++i) {
        if (!std::strcmp(argv[i], "--seconds") && i + 1 < argc)
            seconds = std::atof(argv[++i]);
        else if (!std::strcmp(argv[i], "--rss-minutes") && i + 1 < argc)
            rssMinutes = std::atof(argv[++i]);
        else {
            std::fprintf(stderr, "usage: bench_pipeline [--seconds S] [--rss-minutes M]\n");
            return 64;
        }
    }
    pipeline::tuneAllocatorForSteadyState();  // as hotgauged does
    // The engine's own loops run on the stages' threads; OpenCV's pool would only compete for the
    // same two cores.
    cv::setNumThreads(1);
    const std::string dir = "/tmp/hotgauge_bench_pipeline_" + std::to_string(::getpid());
    fs::create_directories(dir);
    std::printf("bench_pipeline on %u cores, frames preloaded; load average at start: ",
                std::thread::hardware_concurrency());
    std::fflush(stdout);
    std::system("cut -d' ' -f1-3 /proc/loadavg");

    double sustainable2704 = 0;
    for (const auto& [w, h, target] : {std::tuple{2704, 1520, 30.0}, std::tuple{1920, 1080, 60.0}}) {
        std::printf("\n== %dx%d: rendering 16 pairs ...\n", w, h);
        std::fflush(stdout);
        const Station st = makeStation(w, h, 16, dir + "/" + std::to_string(w));
        const double single = singleThreadPairsPerSecond(st, std::min(seconds, 5.0));
        const std::string fast = writeRecording(st, 30.0, "rec30");
        const RunResult r = runPipeline(st, fast, true, 2.0, seconds);
        char what[96];
        std::snprintf(what, sizeof what, "%dx%d sustained (replay at max pace)", w, h);
        printVerdict(what, r.pairsPerSecond, "pairs/s", target, true, single, "single-threaded loop");
        std::printf("   valid %lld of %lld; stage p99 ms:", static_cast<long long>(r.stats.valid),
                    static_cast<long long>(r.stats.published));
        for (int i = 0; i < pipeline::kStageCount; ++i)
            std::printf("%s %s %.2f", i ? "," : "", pipeline::stageName(i), r.stats.stage[i].p99Ms);
        std::printf("\n");
        if (w != 2704) continue;
        sustainable2704 = r.pairsPerSecond;

        // Cameras at 30 pairs/s: latency.
        const RunResult l = runPipeline(st, fast, false, 2.0, seconds);
        printVerdict("latency p99 at 30 pairs/s (capture -> published)", l.stats.latency.p99Ms, "ms", 50.0,
                     false, 1000.0 / single, "one single-threaded measurement, ms");
        std::printf(
            "   measured %.1f pairs/s; latency p50 %.1f ms, max %.1f ms; drops left %lld right %lld\n",
            l.pairsPerSecond, l.stats.latency.p50Ms, l.stats.latency.maxMs,
            static_cast<long long>(l.stats.camera[0].dropped),
            static_cast<long long>(l.stats.camera[1].dropped));

        // Cameras at 60 pairs/s: the registers published after observePair, not behind the planar branch.
        const std::string rec60 = writeRecording(st, 60.0, "rec60");
        const RunResult p60 = runPipeline(st, rec60, false, 2.0, seconds);
        const RunResult o60 = runPipeline(st, rec60, false, 2.0, seconds, false, false);
        printVerdict("latency p99 at 60 pairs/s (capture -> PLC)", p60.stats.latency.p99Ms, "ms", 50.0, false,
                     p60.stats.completeLatency.p99Ms, "behind the planar branch (complete row), ms");
        std::printf(
            "   measured %.1f pairs/s; capture -> PLC p50 %.1f ms, complete row p99 %.1f ms; planar_mode "
            "off: %.1f pairs/s, capture -> PLC p99 %.1f ms (ratio %.2fx against the complete row)\n",
            p60.pairsPerSecond, p60.stats.latency.p50Ms, p60.stats.completeLatency.p99Ms, o60.pairsPerSecond,
            o60.stats.latency.p99Ms,
            p60.stats.completeLatency.p99Ms / std::max(o60.stats.latency.p99Ms, 1e-3));

        // Twice the sustainable rate.
        const double overFps = 2.0 * std::max(sustainable2704, 1.0);
        const std::string over = writeRecording(st, overFps, "recover");
        const RunResult o = runPipeline(st, over, false, 2.0, seconds);
        std::printf("\nat twice the sustainable rate (%.0f pairs/s offered):\n", overFps);
        bool accounted = true;
        for (int k = 0; k < 2; ++k) {
            const pipeline::CameraHealth& c = o.stats.camera[k];
            // Everything captured is measured in a pair, evicted, or unpaired (what is still in
            // flight at stop is released unpaired or counted as evicted by nobody: the remainder).
            const std::int64_t measured = o.stats.published;
            const std::int64_t inFlight = c.frames - measured - c.droppedEvicted - c.droppedBusy - c.unpaired;
            std::printf(
                "   %s: offered %lld = skipped by the source %lld + no buffer %lld + captured %lld; captured "
                "= "
                "measured %lld + evicted %lld + paired while busy %lld + unpaired %lld + in flight at stop "
                "%lld\n",
                k == 0 ? "left " : "right",
                static_cast<long long>(c.droppedBySource + c.droppedNoBuffer + c.frames),
                static_cast<long long>(c.droppedBySource), static_cast<long long>(c.droppedNoBuffer),
                static_cast<long long>(c.frames), static_cast<long long>(measured),
                static_cast<long long>(c.droppedEvicted), static_cast<long long>(c.droppedBusy),
                static_cast<long long>(c.unpaired), static_cast<long long>(inFlight));
            accounted = accounted && inFlight >= 0 && inFlight <= 16;
        }
        std::printf(
            "   measured %.1f pairs/s; latency p99 %.1f ms (bounded: %s); largest queue seen %zu (capacity "
            "4) -> %s\n",
            o.pairsPerSecond, o.stats.latency.p99Ms, o.stats.latency.maxMs < 1000 ? "yes" : "NO", o.maxQueue,
            accounted && o.maxQueue <= 4 && o.stats.latency.maxMs < 1000 ? "met" : "MISSED");

        // Memory after warm-up.
        std::printf("\nresident memory over %.1f min at 30 pairs/s after 5 s warm-up ...\n", rssMinutes);
        std::fflush(stdout);
        const RunResult m = runPipeline(st, fast, false, 5.0, rssMinutes * 60.0, true);
        const double spread = m.rssMaxMiB - m.rssMinMiB;
        std::printf(
            "   RSS start %.1f MiB, end %.1f MiB, min %.1f, max %.1f: spread %.2f MiB (target <= 2 MiB, i.e. "
            "+-1 MiB) -> %s\n",
            m.rssStartMiB, m.rssEndMiB, m.rssMinMiB, m.rssMaxMiB, spread, spread <= 2.0 ? "met" : "MISSED");
    }
    fs::remove_all(dir);
    return 0;
}
