// No heap allocation per pair in steady state (issue #5): the engine's three steps on a reused
// PairWork, and the FFT fuser alone, counted by this binary's own malloc family (glibc's entry
// points, interposed) after a warm-up; every allocation is reported with its call stack.
// Its own binary: the interposed malloc serves every library of the process. A sanitizer build
// owns malloc itself, so there the cases skip (scripts/test runs the suite under ASan as well).
#include <cxxabi.h>
#include <execinfo.h>
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <cstring>
#include <opencv2/core.hpp>
#include <string>
#include <thread>
#include <vector>

#include "core/fusion/fft_fusion.h"
#include "core/measure/measure.h"
#include "core/measure/pairing.h"
#include "core/synth/renderer.h"
#include "core/synth/scene.h"
#include "tests/support/synth_scenes.h"

#ifndef HOTGAUGE_SANITIZE_BUILD
#define HOTGAUGE_SANITIZE_BUILD ""
#endif
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define HOTGAUGE_COUNTS_ALLOCATIONS 0
#else
#define HOTGAUGE_COUNTS_ALLOCATIONS 1
#endif

namespace {

// What the interposed functions record while counting: how many, and the first few stacks.
constexpr int kStacks = 6, kFrames = 24;
std::atomic<bool> gCounting{false};
std::atomic<long> gCount{0};
void* gStack[kStacks][kFrames];
int gDepth[kStacks];
[[maybe_unused]] thread_local bool tInside = false;  // backtrace() itself must not be counted

}  // namespace

#if HOTGAUGE_COUNTS_ALLOCATIONS
#include "tests/support/heap_hooks.h"

void hotgauge::testsupport::onHeapAllocation() {
    if (!gCounting.load(std::memory_order_relaxed) || tInside) return;
    const long i = gCount.fetch_add(1);
    if (i < kStacks) {
        tInside = true;
        gDepth[i] = ::backtrace(gStack[i], kFrames);
        tInside = false;
    }
}
#endif

namespace hotgauge {
namespace {

// A sanitizer build's runtime owns malloc: nothing is interposed there and every count would be 0.
// A macro, so the skip returns from the test itself (GTEST_SKIP in a helper returns from the helper).
bool countsAllocations() { return HOTGAUGE_COUNTS_ALLOCATIONS && std::strlen(HOTGAUGE_SANITIZE_BUILD) == 0; }
#define SKIP_UNLESS_COUNTING()                                                       \
    if (!countsAllocations())                                                        \
    GTEST_SKIP() << "sanitizer build (HOTGAUGE_SANITIZE=" << HOTGAUGE_SANITIZE_BUILD \
                 << "): its runtime owns malloc, which this test must interpose to count"

// Counts the heap allocations `body` makes (on any thread); the stacks of the first ones go
// into `where`. The body runs on a thread of its own, started before counting: its stacks end
// in that thread's start (unwinding up into the test's own frames crashed libgcc's unwinder).
template <typename F>
long allocationsOf(F&& body, std::string& where) {
    gCount = 0;
    std::thread worker([&] {
        gCounting = true;
        body();
        gCounting = false;
    });
    worker.join();
    const long n = gCount.load();
    where.clear();
    for (int i = 0; i < std::min<long>(n, kStacks); ++i) {
        where += "allocation " + std::to_string(i + 1) + ":\n";
        char** names = ::backtrace_symbols(gStack[i], gDepth[i]);
        for (int f = 1; f < gDepth[i]; ++f) {  // frame 0 is onHeapAllocation()
            std::string line = names ? names[f] : "?";
            // "binary(mangled+0x12) [0x...]": demangle the function's name.
            const size_t open = line.find('('), plus = line.find('+', open);
            if (open != std::string::npos && plus != std::string::npos && plus > open + 1) {
                int status = 0;
                char* d = abi::__cxa_demangle(line.substr(open + 1, plus - open - 1).c_str(), nullptr,
                                              nullptr, &status);
                if (status == 0 && d) line = std::string(d) + "  " + line.substr(0, open);
                std::free(d);
            }
            where += "    " + line + "\n";
        }
        std::free(names);
    }
    return n;
}

// The instrument itself: an allocation made while counting is seen (else every case would pass).
TEST(SteadyStateAllocations, TheCounterSeesAnAllocation) {
    SKIP_UNLESS_COUNTING();
    std::string where;
    void* volatile p = nullptr;
    const long n = allocationsOf([&] { p = std::malloc(64); }, where);
    std::free(p);
    EXPECT_EQ(n, 1);
    std::vector<int>* volatile v = nullptr;
    EXPECT_GE(allocationsOf([&] { v = new std::vector<int>(100); }, where), 2);  // operator new too
    delete v;
}

// A small station (1352x760: a band of 384 x ~100 px), calibrated with the true intrinsics.
class EngineAllocations : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        cv::setNumThreads(1);  // as the daemon: the stages' threads run the engine's loops
        spec_ = new SceneSpec();
        synth::resizeCameras(*spec_, 1352, 760);
        spec_->timing.frames = 6;
        spec_->timing.dropProbability = 0;
        synth::Renderer renderer(*spec_);
        frames_ = new std::vector<cv::Mat>[2];
        for (Side side : {Side::Left, Side::Right})
            for (const synth::FrameTime& f : synth::frameSchedule(*spec_, side))
                frames_[sideIndex(side)].push_back(renderer.frame(side, f));
        const calib::ShotCalibration sc = testsupport::calibrateGivenTrueIntrinsics(renderer);
        ASSERT_TRUE(sc.ok()) << sc.error;
        engine_ = new measure::MeasurementEngine(sc.calibration, measure::MeasureOptions{});
    }
    static void TearDownTestSuite() {
        delete engine_;
        delete[] frames_;
        delete spec_;
    }

    // The daemon's way: the three steps on one PairWork, reused from pair to pair.
    static void measurePair(const cv::Mat& l, const cv::Mat& r, measure::TrackState& track,
                            measure::PairWork& work) {
        engine_->observePair(l, r, track, work);
        engine_->registerBand(l, r, track.board, work);
        engine_->fusePair(work);
        engine_->sizePair(work);
    }

    static SceneSpec* spec_;
    static std::vector<cv::Mat>* frames_;
    static measure::MeasurementEngine* engine_;
};
SceneSpec* EngineAllocations::spec_ = nullptr;
std::vector<cv::Mat>* EngineAllocations::frames_ = nullptr;
measure::MeasurementEngine* EngineAllocations::engine_ = nullptr;

// Valid pairs: after one pass over the frames (the work's buffers grown, the fuser planned for
// the band), a second pass allocates nothing.
TEST_F(EngineAllocations, ValidPairsAllocateNothingOnceWarm) {
    SKIP_UNLESS_COUNTING();
    measure::TrackState track;
    measure::PairWork work;
    const size_t n = frames_[0].size();
    for (size_t i = 0; i < n; ++i) measurePair(frames_[0][i], frames_[1][i], track, work);
    int valid = 0, planar = 0;
    std::string where;
    const long count = allocationsOf(
        [&] {
            for (size_t i = 0; i < n; ++i) {
                measurePair(frames_[0][i], frames_[1][i], track, work);
                valid += work.m.valid;
                planar += work.haveBand;
            }
        },
        where);
    // The path this case is about ran: valid pairs, with a band fused and sized.
    ASSERT_GT(valid, 0) << work.m.invalidReason;
    ASSERT_GT(planar, 0);
    EXPECT_EQ(count, 0) << count << " heap allocations in " << n << " pairs; the first:\n" << where;
}

// Refused pairs (no bar in either camera, or in one of them) allocate nothing either: the
// reason is text in a fixed buffer, not a formatted string.
TEST_F(EngineAllocations, RefusedPairsAllocateNothing) {
    SKIP_UNLESS_COUNTING();
    const cv::Mat dark[2] = {cv::Mat::zeros(frames_[0][0].size(), frames_[0][0].type()),
                             cv::Mat::zeros(frames_[1][0].size(), frames_[1][0].type())};
    measure::TrackState track;
    measure::PairWork work;
    auto both = [&] {
        measurePair(frames_[0][0], frames_[1][0], track, work);  // the bar tracked, then lost
        measurePair(dark[0], dark[1], track, work);
        measurePair(frames_[0][1], dark[1], track, work);
    };
    both();
    std::string where;
    const long count = allocationsOf(both, where);
    EXPECT_FALSE(work.m.valid);
    EXPECT_EQ(work.m.invalidReason, "right camera: no bar: nothing brighter than the background");
    EXPECT_EQ(count, 0) << count << " heap allocations in 3 pairs; the first:\n" << where;
}

// The fuser's transforms for band heights whose FFTW plans buffered (96, 120: a malloc per
// column of the half spectrum), one whose plan never did (100) and a column length with the
// radix-19 pass (152): fuse() allocates nothing once `fused` has its size.
TEST(FuserAllocations, FuseAllocatesNothing) {
    SKIP_UNLESS_COUNTING();
    for (const cv::Size size :
         {cv::Size(384, 96), cv::Size(384, 120), cv::Size(384, 100), cv::Size(200, 152)}) {
        fusion::FftFusionOptions fo;
        fo.threads = 1;
        fo.effort = fusion::FftPlanEffort::Estimate;
        fusion::FftFuser fuser(size, fo);
        cv::Mat a(size, CV_32F), b(size, CV_32F), fused;
        cv::randu(a, 0.0, 1.0);
        cv::randu(b, 0.0, 1.0);
        ASSERT_EQ(fuser.fuse(a, b, fused), "");
        std::string where, err;
        const long count =
            allocationsOf([&] { err = fuser.fuse(a, b, fused).empty() ? "" : "failed"; }, where);
        EXPECT_EQ(err, "");
        EXPECT_EQ(count, 0) << size << ": " << count << " heap allocations; the first:\n" << where;
    }
}

// The daemon's pair stage: streaming pairs from two cameras 4 ms apart, one camera dropping a
// frame now and then, frames expired and flushed as the stage does — nothing allocated once the
// queues have held the most they will (a std::deque allocated a block every few dozen frames).
TEST(PairerAllocations, StreamingPairsAllocateNothingOnceWarm) {
    SKIP_UNLESS_COUNTING();
    const std::int64_t period = 33'333'333;
    measure::Pairer pairer(period / 2, period / 2);
    long unpaired = 0, pairs = 0;
    pairer.onUnpaired([&](int, const measure::StampRef&) { ++unpaired; });
    std::int64_t frame = 0;
    const auto stream = [&](int frames) {
        for (int i = 0; i < frames; ++i, ++frame) {
            if (frame % 37 != 5) pairer.pushLeft({frame * period, frame, frame % 8});
            pairer.pushRight({frame * period + 4'000'000, frame, frame % 8});
            pairer.expire(4 * period);
            while (pairer.next(false)) ++pairs;
        }
    };
    stream(200);  // warm: the queues reach the most they hold
    std::string where;
    const long count = allocationsOf([&] { stream(5000); }, where);
    EXPECT_EQ(count, 0) << count << " heap allocations in 5000 frames; the first:\n" << where;
    EXPECT_GT(pairs, 5000 * 36 / 37);  // it did pair (every frame but the left camera's drops)
    EXPECT_GT(unpaired, 0);
}

}  // namespace
}  // namespace hotgauge
