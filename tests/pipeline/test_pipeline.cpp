// The measuring pipeline with the real engine and sources: the same diameters as the engine run
// pair by pair, exact accounting of every frame under overload, prompt stop, and per-thread
// progress that shows a stalled stage. Also run under ThreadSanitizer by scripts/test.
#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <memory>
#include <opencv2/core.hpp>
#include <sstream>
#include <thread>

#include "core/measure/pairing.h"
#include "core/synth/renderer.h"
#include "core/synth/scene.h"
#include "io/log.h"
#include "io/modbus_table.h"
#include "io/recording.h"
#include "io/replay_source.h"
#include "io/synthetic_source.h"
#include "pipeline/pipeline.h"
#include "pipeline/plc_interface.h"
#include "pipeline/sinks.h"
#include "tests/support/files.h"
#include "tests/support/synth_scenes.h"

namespace hotgauge::pipeline {
namespace {

namespace fs = std::filesystem;

// A small station (676x380 cameras: the bar ~20 px wide) rendered into a recording once per
// process (ctest runs each case as its own process), calibrated with the true intrinsics so the
// slow intrinsics shots are not rendered.
class PipelineTest : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        cv::setNumThreads(1);  // the stages are the threads under test
        dir_ = testsupport::freshTempDir("pipeline");
        spec_ = new SceneSpec();
        synth::resizeCameras(*spec_, 676, 380);
        spec_->timing.frames = 12;
        spec_->timing.dropProbability = 0.1;  // pairing has work to do
        synth::Renderer renderer(*spec_);
        io::RecordingWriter writer;
        ASSERT_EQ(writer.open(dir_ + "/recording"), "");
        for (Side side : {Side::Left, Side::Right})
            for (const synth::FrameTime& f : synth::frameSchedule(*spec_, side))
                ASSERT_EQ(writer.writeFrame(side, {f.index, f.monoNs}, renderer.frame(side, f)), "");
        ASSERT_EQ(writer.finish({}), "");
        const calib::ShotCalibration sc = testsupport::calibrateGivenTrueIntrinsics(renderer);
        ASSERT_TRUE(sc.ok()) << sc.error;
        engine_ = new measure::MeasurementEngine(sc.calibration, measure::MeasureOptions{});
    }
    static void TearDownTestSuite() {
        delete engine_;
        delete spec_;
        fs::remove_all(dir_);
    }

    // The suite's engine, not owned by the pipeline.
    static std::shared_ptr<const measure::MeasurementEngine> engine() {
        return std::shared_ptr<const measure::MeasurementEngine>(std::shared_ptr<void>(), engine_);
    }

    static std::string dir_;
    static SceneSpec* spec_;
    static measure::MeasurementEngine* engine_;
};
std::string PipelineTest::dir_;
SceneSpec* PipelineTest::spec_ = nullptr;
measure::MeasurementEngine* PipelineTest::engine_ = nullptr;

// The daemon's diameters on a replay are what the engine gives pair by pair, as `hotgauge
// measure` runs it: same pairs, same order, same tracking, bit for bit.
TEST_F(PipelineTest, MaxPaceReplayGivesTheEngineResultsPairByPair) {
    io::RecordingReader reader;
    ASSERT_EQ(reader.open(dir_ + "/recording"), "");
    const auto left = io::pairingRefs(reader.stamps(Side::Left)),
               right = io::pairingRefs(reader.stamps(Side::Right));
    const auto pairs = measure::pairAll(left, right, measure::halfMedianIntervalNs(left));
    ASSERT_GE(pairs.size(), 6u);
    std::vector<measure::Measurement> want;
    measure::TrackState track;
    for (const measure::FramePair& p : pairs) {
        cv::Mat l, r;
        ASSERT_EQ(reader.readFrame(Side::Left, static_cast<size_t>(p.left.position), l), "");
        ASSERT_EQ(reader.readFrame(Side::Right, static_cast<size_t>(p.right.position), r), "");
        want.push_back(engine_->measure(l, r, track));
    }

    io::ReplayOptions ro;
    ro.dir = dir_ + "/recording";
    ro.maxPace = true;
    std::array<io::FrameSourcePtr, 2> src;
    ASSERT_EQ(io::openReplay(ro, src[0], src[1]), "");
    CollectingSink sink, observedSink(0, SinkTiming::Observed);
    Pipeline pipe(engine(), std::move(src), PipelineOptions{}, {&sink, &observedSink});
    pipe.start();
    ASSERT_TRUE(pipe.waitFinished(std::chrono::minutes(5)));
    pipe.stop();
    const std::vector<PublishedMeasurement> got = sink.all();
    ASSERT_EQ(got.size(), pairs.size());
    // The registers' publication of each pair: the same pair and the same true diameter, height
    // and validity as its complete row, before it, with the planar fields not known yet.
    const std::vector<PublishedMeasurement> early = observedSink.all();
    ASSERT_EQ(early.size(), got.size());
    for (size_t i = 0; i < got.size(); ++i) {
        SCOPED_TRACE("observed pair " + std::to_string(i));
        EXPECT_EQ(early[i].sequence, got[i].sequence);
        EXPECT_EQ(early[i].leftIndex, got[i].leftIndex);
        EXPECT_EQ(early[i].m.valid, got[i].m.valid);
        EXPECT_EQ(early[i].m.invalidReason, got[i].m.invalidReason);
        EXPECT_EQ(early[i].m.diameterMm, got[i].m.diameterMm);
        EXPECT_EQ(early[i].m.heightMm, got[i].m.heightMm);
        EXPECT_TRUE(std::isnan(early[i].m.diameterPlanarMm));
        EXPECT_TRUE(std::isnan(early[i].m.qr));
        EXPECT_LE(early[i].publishedMonoNs, got[i].publishedMonoNs);
    }
    int valid = 0;
    for (size_t i = 0; i < got.size(); ++i) {
        SCOPED_TRACE("pair " + std::to_string(i));
        EXPECT_EQ(got[i].sequence, i + 1);
        EXPECT_TRUE(got[i].fromPair);
        EXPECT_EQ(got[i].leftIndex, pairs[i].left.index);
        EXPECT_EQ(got[i].rightIndex, pairs[i].right.index);
        EXPECT_EQ(got[i].m.valid, want[i].valid);
        EXPECT_EQ(got[i].m.invalidReason, want[i].invalidReason);
        if (want[i].valid) {
            EXPECT_EQ(got[i].m.diameterMm, want[i].diameterMm);
            EXPECT_EQ(got[i].m.heightMm, want[i].heightMm);
            EXPECT_EQ(std::isnan(got[i].m.diameterPlanarMm), std::isnan(want[i].diameterPlanarMm));
            if (!std::isnan(want[i].diameterPlanarMm)) {
                EXPECT_EQ(got[i].m.diameterPlanarMm, want[i].diameterPlanarMm);
            }
            ++valid;
        }
    }
    // The scene is an endless 190 mm bar: the pipeline must have measured it, not just agreed.
    EXPECT_GE(valid, static_cast<int>(pairs.size()) - 1);
    const PipelineStats s = pipe.stats();
    EXPECT_EQ(s.published, static_cast<std::int64_t>(pairs.size()));
    EXPECT_EQ(s.camera[0].dropped + s.camera[1].dropped, 0);
    EXPECT_TRUE(s.finished);
}

// Runs a recording at max pace through `engine`, with `setup` called on the pipeline before it
// starts; the complete publications, and the pipeline's figures at the end.
template <class Setup>
std::vector<PublishedMeasurement> replayAtMaxPace(const std::string& dir,
                                                  std::shared_ptr<const measure::MeasurementEngine> engine,
                                                  Setup setup, PipelineStats* stats = nullptr,
                                                  const PipelineOptions& options = {}) {
    io::ReplayOptions ro;
    ro.dir = dir;
    ro.maxPace = true;
    std::array<io::FrameSourcePtr, 2> src;
    EXPECT_EQ(io::openReplay(ro, src[0], src[1]), "");
    CollectingSink sink;
    Pipeline pipe(std::move(engine), std::move(src), options, {&sink});
    setup(pipe);
    pipe.start();
    EXPECT_TRUE(pipe.waitFinished(std::chrono::minutes(5)));
    pipe.stop();
    if (stats) *stats = pipe.stats();
    return sink.all();
}

// A replay at max pace while a stage is stalled: the rings fill behind it and the pair stage
// then takes several frames of each camera at once. Every pair is still measured, the same as
// pairAll's (the wait is shortened to one frame period so that frames queued two deep would
// expire at once, as four deep did with the default wait on a loaded machine).
TEST_F(PipelineTest, MaxPaceReplayMeasuresEveryPairBehindAStalledStage) {
    io::RecordingReader reader;
    ASSERT_EQ(reader.open(dir_ + "/recording"), "");
    const auto left = io::pairingRefs(reader.stamps(Side::Left)),
               right = io::pairingRefs(reader.stamps(Side::Right));
    const auto pairs = measure::pairAll(left, right, measure::halfMedianIntervalNs(left));
    ASSERT_GE(pairs.size(), 6u);
    PipelineOptions po;
    po.maxPairWaitNs = 2 * measure::halfMedianIntervalNs(left);
    PipelineStats s;
    const std::vector<PublishedMeasurement> got = replayAtMaxPace(
        dir_ + "/recording", engine(), [](Pipeline& p) { p.injectStall(StageThread::Register, 1500); }, &s,
        po);
    ASSERT_EQ(got.size(), pairs.size());
    for (size_t i = 0; i < got.size(); ++i) {
        EXPECT_EQ(got[i].leftIndex, pairs[i].left.index) << "pair " << i;
        EXPECT_EQ(got[i].rightIndex, pairs[i].right.index) << "pair " << i;
        EXPECT_EQ(got[i].leftUtcNs, 0) << "a recording has no wall clock";
    }
    EXPECT_EQ(s.camera[0].unpaired + s.camera[1].unpaired,
              static_cast<std::int64_t>(left.size() + right.size() - 2 * pairs.size()));
}

// tolerance.sigma_rule_mode on, judged once per pair before any sink (PlcInterface as the rule,
// with the tolerance in force): a pair whose diameter sigma exceeds a quarter of the smaller
// tolerance is not valid in the registers, the alarms, the latest measurement and both
// publications alike, with the reason; a pair within it, and every pair with the rule off, keeps
// the engine's verdict.
TEST_F(PipelineTest, TheSigmaRuleRefusesAPairLessSureThanAQuarterOfTheToleranceInEverySink) {
    const auto free = replayAtMaxPace(dir_ + "/recording", engine(), [](Pipeline&) {});
    std::vector<double> sigmas;
    for (const PublishedMeasurement& p : free)
        if (p.m.valid) sigmas.push_back(p.m.diameterSigmaMm);
    ASSERT_GE(sigmas.size(), 4u);
    std::sort(sigmas.begin(), sigmas.end());
    // A quarter of the tolerance between two of the pairs' sigmas: some refused, some kept.
    const size_t split = sigmas.size() / 2;
    ASSERT_GT(sigmas[split] - sigmas[split - 1], 1e-6) << "two pairs alike: pick another split";
    const double quarter = 0.5 * (sigmas[split - 1] + sigmas[split]);

    struct Run {
        std::vector<PublishedMeasurement> observed, complete;
        PublishedMeasurement latest;
        std::uint16_t status = 0;
        AlarmState alarms;
        std::int64_t valid = 0;
    };
    auto run = [&](bool rule, const Setpoints& sp) {
        io::ReplayOptions ro;
        ro.dir = dir_ + "/recording";
        ro.maxPace = true;
        std::array<io::FrameSourcePtr, 2> src;
        EXPECT_EQ(io::openReplay(ro, src[0], src[1]), "");
        io::RegisterTable table(reg::kTableSize);
        PlcOptions po;
        po.sigmaRule = rule;
        po.alarms = {1, 0.0, false};
        PlcInterface plc(table, po, sp);
        LatestMeasurement latest;
        CollectingSink complete, observed(0, SinkTiming::Observed);
        Pipeline pipe(engine(), std::move(src), PipelineOptions{}, {&latest, &plc, &observed, &complete},
                      &plc);
        pipe.start();
        EXPECT_TRUE(pipe.waitFinished(std::chrono::minutes(5)));
        pipe.stop();
        Run r{observed.all(), complete.all(), latest.latest(), 0, plc.alarms(), pipe.stats().valid};
        std::uint16_t st = 0;
        EXPECT_TRUE(table.read(reg::kStatus, std::span<std::uint16_t>(&st, 1)));
        r.status = st;
        return r;
    };
    Setpoints sp;
    sp.nominalMm = 190.0;
    sp.toleranceMinusMm = 3 * 4 * quarter;  // the larger side: it does not count
    sp.tolerancePlusMm = 4 * quarter;
    for (bool rule : {true, false}) {
        SCOPED_TRACE(rule ? "rule on" : "rule off");
        const Run r = run(rule, sp);
        ASSERT_EQ(r.complete.size(), free.size());
        ASSERT_EQ(r.observed.size(), free.size());
        std::int64_t valid = 0, refused = 0;
        for (size_t i = 0; i < free.size(); ++i) {
            SCOPED_TRACE("pair " + std::to_string(i));
            const bool want = free[i].m.valid && (!rule || free[i].m.diameterSigmaMm <= quarter);
            EXPECT_EQ(r.observed[i].m.valid, want);
            EXPECT_EQ(r.complete[i].m.valid, want);
            EXPECT_EQ(r.complete[i].m.invalidReason, r.observed[i].m.invalidReason);
            EXPECT_EQ(r.complete[i].m.diameterMm, free[i].m.diameterMm);
            if (free[i].m.valid && !want) {
                ++refused;
                EXPECT_NE(r.complete[i].m.invalidReason.view().find("> a quarter of the tolerance"),
                          std::string_view::npos)
                    << r.complete[i].m.invalidReason;
            }
            valid += want;
        }
        EXPECT_EQ(refused > 0, rule);
        EXPECT_GT(valid, 0);
        EXPECT_EQ(r.valid, valid);  // the pipeline's own count follows the verdict
        EXPECT_EQ(r.latest.m.valid, r.complete.back().m.valid);
        EXPECT_EQ((r.status & kStatusValid) != 0, r.complete.back().m.valid);
    }
    // Every pair less sure than the tolerance allows, the product far off nominal: with the rule
    // on no diameter reaches the alarms; off, the over-tolerance alarm is raised.
    Setpoints offProduct = sp;
    offProduct.nominalMm = 150.0;
    offProduct.toleranceMinusMm = offProduct.tolerancePlusMm = 0.5 * 4 * sigmas.front();
    const Run on = run(true, offProduct), off = run(false, offProduct);
    EXPECT_EQ(on.valid, 0);
    EXPECT_EQ(on.alarms.raisedCount, 0);
    EXPECT_EQ(on.alarms.active, 0u);
    EXPECT_GT(off.valid, 0);
    EXPECT_TRUE(off.alarms.active & kOver);
}

// The registers do not wait for the planar branch: with the fusion stage stuck, pairs keep being
// observed and published to the PLC's sink, while no row is complete; once it moves again every
// row completes, in order.
TEST_F(PipelineTest, TheRegistersDoNotWaitForAStalledPlanarBranch) {
    io::ReplayOptions ro;
    ro.dir = dir_ + "/recording";
    ro.maxPace = true;
    std::array<io::FrameSourcePtr, 2> src;
    ASSERT_EQ(io::openReplay(ro, src[0], src[1]), "");
    CollectingSink complete, observed(0, SinkTiming::Observed);
    PipelineOptions po;
    Pipeline pipe(engine(), std::move(src), po, {&complete, &observed});
    pipe.injectStall(StageThread::Fuse, 4000);
    pipe.start();
    // Up to one pair per job can be observed while the fusion holds every job behind it.
    for (int i = 0; i < 300 && observed.all().size() < static_cast<size_t>(po.pairsInFlight - 1); ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    const size_t early = observed.all().size(), done = complete.all().size();
    ASSERT_TRUE(pipe.waitFinished(std::chrono::minutes(5)));
    pipe.stop();
    EXPECT_GE(early, static_cast<size_t>(po.pairsInFlight - 1)) << "pairs did not reach the registers";
    EXPECT_EQ(done, 0u) << "a row was completed through a stalled fusion stage";
    const std::vector<PublishedMeasurement> rows = complete.all();
    ASSERT_EQ(rows.size(), observed.all().size());
    for (size_t i = 0; i < rows.size(); ++i) EXPECT_EQ(rows[i].sequence, i + 1);
}

// measurement.planar_mode off: the same true diameters, heights and validity pair by pair, no
// planar field, and nothing for the planar stages to do.
TEST_F(PipelineTest, WithoutThePlanarBranchTheTrueDiametersAreTheSame) {
    measure::MeasureOptions off;
    off.planar = measure::PlanarMode::Off;
    auto trueOnly = std::make_shared<const measure::MeasurementEngine>(engine_->calibration(), off);
    PipelineStats offStats;
    const auto with = replayAtMaxPace(dir_ + "/recording", engine(), [](Pipeline&) {});
    const auto without = replayAtMaxPace(
        dir_ + "/recording", trueOnly, [](Pipeline&) {}, &offStats);
    ASSERT_EQ(with.size(), without.size());
    int valid = 0;
    for (size_t i = 0; i < with.size(); ++i) {
        SCOPED_TRACE("pair " + std::to_string(i));
        EXPECT_EQ(without[i].m.valid, with[i].m.valid);
        EXPECT_EQ(without[i].m.diameterMm, with[i].m.diameterMm);
        EXPECT_EQ(without[i].m.heightMm, with[i].m.heightMm);
        EXPECT_TRUE(std::isnan(without[i].m.diameterPlanarMm));
        EXPECT_TRUE(std::isnan(without[i].m.qr));
        valid += with[i].m.valid && !std::isnan(with[i].m.diameterPlanarMm);
    }
    EXPECT_GT(valid, 0) << "the planar branch gave nothing to compare with";
    EXPECT_EQ(offStats.stage[static_cast<int>(Stage::Fuse)].count, 0);
}

// An OpenCV error inside a step ends neither the stage's thread nor the run: in the observe step
// the pair is refused and says why, in the planar branch the pair keeps its true diameter and its
// planar fields are NaN; each is counted, and every other pair is measured as usual.
TEST_F(PipelineTest, AnOpenCvErrorInAStepRefusesThatPairAndIsCounted) {
    const auto clean = replayAtMaxPace(dir_ + "/recording", engine(), [](Pipeline&) {});
    for (StageThread stage : {StageThread::Observe, StageThread::Fuse}) {
        SCOPED_TRACE(threadName(static_cast<int>(stage)));
        PipelineStats st;
        const auto got = replayAtMaxPace(
            dir_ + "/recording", engine(), [stage](Pipeline& p) { p.injectError(stage); }, &st);
        ASSERT_EQ(got.size(), clean.size());
        EXPECT_EQ(st.stageErrors, 1);
        ASSERT_TRUE(clean[0].m.valid);
        if (stage == StageThread::Observe) {
            EXPECT_FALSE(got[0].m.valid);
            EXPECT_EQ(got[0].m.invalidReason.view().rfind("the measurement failed: ", 0), 0u)
                << got[0].m.invalidReason;
        } else {
            EXPECT_TRUE(got[0].m.valid);
            EXPECT_EQ(got[0].m.diameterMm, clean[0].m.diameterMm);
            EXPECT_TRUE(std::isnan(got[0].m.diameterPlanarMm));
        }
        for (size_t i = 1; i < got.size(); ++i) EXPECT_EQ(got[i].m.valid, clean[i].m.valid) << "pair " << i;
    }
}

// A live source faster than the measurement: the capture stage drops (oldest first, never
// waiting), and every frame offered is accounted for exactly once: measured in a pair, dropped,
// or unpaired.
TEST_F(PipelineTest, LiveOverloadAccountsForEveryFrameOffered) {
    // The recording's frames re-stamped 2 ms apart (500 fps): far beyond what is measured here.
    const std::string fast = dir_ + "/fast";
    {
        io::RecordingReader reader;
        ASSERT_EQ(reader.open(dir_ + "/recording"), "");
        io::RecordingWriter writer;
        ASSERT_EQ(writer.open(fast), "");
        for (Side side : {Side::Left, Side::Right})
            for (int pass = 0; pass < 10; ++pass)
                for (size_t i = 0; i < reader.stamps(side).size(); ++i) {
                    const io::FrameStamp st = reader.stamps(side)[i];
                    cv::Mat img;
                    ASSERT_EQ(reader.readFrame(side, i, img), "");
                    const std::int64_t index = pass * spec_->timing.frames + st.index;
                    ASSERT_EQ(
                        writer.writeFrame(
                            side, {index, 1'000'000'000 + index * 2'000'000 + sideIndex(side) * 100'000},
                            img),
                        "");
                }
        ASSERT_EQ(writer.finish({}), "");
    }
    io::ReplayOptions ro;
    ro.dir = fast;
    ro.preload = true;  // decoding is not what is measured here
    std::array<io::FrameSourcePtr, 2> src;
    ASSERT_EQ(io::openReplay(ro, src[0], src[1]), "");
    ASSERT_TRUE(src[0]->format().live);
    io::RecordingReader reader;
    ASSERT_EQ(reader.open(fast), "");
    const std::int64_t offered[2] = {static_cast<std::int64_t>(reader.stamps(Side::Left).size()),
                                     static_cast<std::int64_t>(reader.stamps(Side::Right).size())};
    CollectingSink sink;
    Pipeline pipe(engine(), std::move(src), PipelineOptions{}, {&sink});
    pipe.start();
    ASSERT_TRUE(pipe.waitFinished(std::chrono::minutes(5)));
    pipe.stop();
    const PipelineStats s = pipe.stats();
    const std::int64_t measured = static_cast<std::int64_t>(sink.all().size());
    EXPECT_EQ(s.published, measured);
    EXPECT_GT(measured, 0);
    for (int k = 0; k < 2; ++k) {
        SCOPED_TRACE(k == 0 ? "left" : "right");
        const CameraHealth& c = s.camera[k];
        // Offered = skipped by the source (behind its clock) + no buffer + captured; captured =
        // measured in a pair + evicted + paired while every stage was busy + unpaired.
        EXPECT_EQ(c.droppedBySource + c.frames + c.droppedNoBuffer, offered[k]);
        EXPECT_EQ(measured + c.droppedEvicted + c.droppedBusy + c.unpaired, c.frames);
        EXPECT_GT(c.dropped, 0) << "the overload did not happen: the test proves nothing";
    }
}

// Live sources (the synthetic station rendering) and a stop: every thread has been turning, and
// stop() returns with all of them joined.
TEST_F(PipelineTest, StopsPromptlyWithLiveSourcesAndEveryThreadBeats) {
    std::array<io::FrameSourcePtr, 2> src;
    io::makeSyntheticSources(*spec_, src[0], src[1]);
    LatestMeasurement latest;
    Pipeline pipe(engine(), std::move(src), PipelineOptions{}, {&latest});
    pipe.start();
    // Wait (generously: the machine is shared) for a few measurements.
    for (int i = 0; i < 600 && latest.latest().sequence < 3; ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
    // Every thread turns again (a capture thread only between two renders, which take long under
    // a sanitizer: wait for it, generously).
    const auto b0 = pipe.beats();
    auto b1 = b0;
    auto allTurned = [&] {
        for (int t = 0; t < kThreadCount; ++t)
            if (b1[static_cast<size_t>(t)] <= b0[static_cast<size_t>(t)]) return false;
        return true;
    };
    for (int i = 0; i < 600 && !allTurned(); ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
        b1 = pipe.beats();
    }
    pipe.stop();
    EXPECT_GE(latest.latest().sequence, 3u);
    EXPECT_TRUE(latest.lastValid().m.valid);
    EXPECT_NEAR(latest.lastValid().m.diameterMm, spec_->bar.diameterMm, 1.0);
    for (int t = 0; t < kThreadCount; ++t)
        EXPECT_GT(b1[static_cast<size_t>(t)], b0[static_cast<size_t>(t)]) << threadName(t);
    EXPECT_FALSE(pipe.finished());  // live sources never finish
}

// The watchdog's evidence: a stage that stops taking work stops counting, the others go on.
TEST_F(PipelineTest, AStalledStageStopsItsBeatsOnly) {
    std::array<io::FrameSourcePtr, 2> src;
    io::makeSyntheticSources(*spec_, src[0], src[1]);
    Pipeline pipe(engine(), std::move(src), PipelineOptions{}, {});
    pipe.start();
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    pipe.injectStall(StageThread::Fuse, 3000);
    std::this_thread::sleep_for(std::chrono::milliseconds(200));  // it finishes its current turn
    const auto b0 = pipe.beats();
    std::this_thread::sleep_for(std::chrono::milliseconds(1000));
    const auto b1 = pipe.beats();
    pipe.stop();
    EXPECT_EQ(b1[static_cast<size_t>(StageThread::Fuse)], b0[static_cast<size_t>(StageThread::Fuse)]);
    EXPECT_GT(b1[static_cast<size_t>(StageThread::Pair)], b0[static_cast<size_t>(StageThread::Pair)]);
    EXPECT_GT(b1[static_cast<size_t>(StageThread::Publish)], b0[static_cast<size_t>(StageThread::Publish)]);
}

int countOf(const std::string& text, const std::string& what) {
    int n = 0;
    for (size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
    return n;
}

// Broken frames in the middle of a replay (a truncated PNG, twice, and a frame of another size):
// skipped, each counted as an error frame of its camera, the log naming the file once per cause;
// every other pair is measured.
TEST_F(PipelineTest, BadFramesInAReplayAreNamedCountedAndSkipped) {
    const std::string rec = dir_ + "/broken";
    fs::remove_all(rec);
    fs::copy(dir_ + "/recording", rec, fs::copy_options::recursive);
    io::RecordingReader reader;
    ASSERT_EQ(reader.open(rec), "");
    const auto& ls = reader.stamps(Side::Left);
    const auto& rs = reader.stamps(Side::Right);
    ASSERT_GE(ls.size(), 8u);
    ASSERT_GE(rs.size(), 8u);
    const std::string truncated[2] = {reader.framePath(Side::Left, 3), reader.framePath(Side::Left, 5)};
    const std::string otherSize = reader.framePath(Side::Right, 4);
    for (const std::string& f : truncated) fs::resize_file(f, fs::file_size(f) / 2);
    ASSERT_EQ(io::writeImage(otherSize, cv::Mat(100, 60, CV_8UC1, cv::Scalar(90))), "");
    // The pairs of the frames that remain.
    std::vector<measure::StampRef> left, right;
    for (size_t i = 0; i < ls.size(); ++i)
        if (i != 3 && i != 5) left.push_back({ls[i].monoNs, ls[i].index, static_cast<std::int64_t>(i)});
    for (size_t i = 0; i < rs.size(); ++i)
        if (i != 4) right.push_back({rs[i].monoNs, rs[i].index, static_cast<std::int64_t>(i)});
    const auto pairs = measure::pairAll(left, right, measure::halfMedianIntervalNs(io::pairingRefs(ls)));

    std::ostringstream log;
    auto sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(log);
    io::moduleLogger("pipeline")->sinks().push_back(sink);
    PipelineStats s;
    const std::vector<PublishedMeasurement> got = replayAtMaxPace(
        rec, engine(), [](Pipeline&) {}, &s);
    auto& sinks = io::moduleLogger("pipeline")->sinks();
    sinks.erase(std::remove(sinks.begin(), sinks.end(), sink), sinks.end());

    EXPECT_EQ(s.camera[0].errorFrames, 2);
    EXPECT_EQ(s.camera[1].errorFrames, 1);
    const std::string text = log.str();
    EXPECT_EQ(countOf(text, truncated[0]), 1) << text;  // the first of its cause, named
    EXPECT_EQ(countOf(text, "frame skipped, counted as an error frame"), 2) << text;
    EXPECT_NE(text.find(truncated[0] + ": cannot decode image"), std::string::npos) << text;
    EXPECT_NE(text.find(otherSize + ": the image is 60x100 8-bit, unlike the recording's first 676x380"),
              std::string::npos)
        << text;
    ASSERT_EQ(got.size(), pairs.size());
    for (size_t i = 0; i < got.size(); ++i) {
        EXPECT_EQ(got[i].leftIndex, pairs[i].left.index) << "pair " << i;
        EXPECT_EQ(got[i].rightIndex, pairs[i].right.index) << "pair " << i;
    }
}

}  // namespace
}  // namespace hotgauge::pipeline
