// The measurement engine end to end on rendered stations (half-size 1352x760, focal scaled, a
// few pairs each), against the synthetic truth: the accuracy targets, the degenerate
// baseline along the bar flagged invalid, frames without a bar and broken frames invalid.
#include <gtest/gtest.h>

#include <cmath>

#include "tests/core/measure_synth_harness.h"

namespace hotgauge {
namespace {

using measuretest::Geometry;
using measuretest::GeometryResult;

// At half size a pixel is ~5 mm on the table: the targets stated for full size (0.2 mm RMS,
// 0.6 mm max) are scaled by 2 in the pixel-bound terms.
constexpr double kScale = 0.5;
constexpr double kRmsTolMm = 0.2 / kScale;
constexpr double kMaxTolMm = 0.6 / kScale;
constexpr double kHeightTolMm = 2.0;

measuretest::IntrinsicsCache& cache() {
    static measuretest::IntrinsicsCache c;
    return c;
}

GeometryResult run(const std::string& name, void (*edit)(SceneSpec&), int pairs = 3, bool expectValid = true) {
    Geometry g;
    g.name = name;
    g.spec = measuretest::scaledScene(kScale);
    edit(g.spec);
    g.pairs = pairs;
    g.expectValid = expectValid;
    const GeometryResult r = measuretest::runGeometry(g, measure::MeasureOptions{}, &cache());
    std::printf("[ measured ] %-28s pairs %d bar %d valid %d: RMS %.3f max %.3f planar %+.3f height %.3f mm, "
                "%.1f ms/pair, %.1f s\n",
                name.c_str(), r.pairs, r.withBar, r.valid, r.rmsMm, r.maxMm, r.planarRmsMm, r.heightMaxMm, r.measureMs,
                r.totalS);
    for (const auto& [why, n] : r.invalidReasons) std::printf("[ invalid  ] %d x %s\n", n, why.c_str());
    return r;
}

// `slack` > 1 only where the engine is known to miss the target (docs/accuracy.md lists them):
// the test then holds the measured level so a regression still shows.
void expectTargets(const GeometryResult& r, double slack = 1.0) {
    ASSERT_TRUE(r.error.empty()) << r.error;
    ASSERT_GT(r.withBar, 0);
    EXPECT_EQ(r.validWithBar, r.withBar) << r.name << ": every pair with a bar valid";
    EXPECT_EQ(r.validWithoutBar, 0);
    EXPECT_LE(r.rmsMm, slack * kRmsTolMm) << r.name;
    EXPECT_LE(r.maxMm, slack * kMaxTolMm) << r.name;
    EXPECT_LE(r.heightMaxMm, kHeightTolMm) << r.name;
}

TEST(MeasureSynth, BaselineAcrossTheBar) {
    const GeometryResult r = run("across", [](SceneSpec&) {});
    expectTargets(r);
    // The viewing angle inflates the planar width by ~D/cos(theta) (PHYSICS.md): +3 %.
    EXPECT_GT(r.planarRmsMm, 3.0);
}

TEST(MeasureSynth, TiltedUnequalCamerasAndATurnedBar) {
    expectTargets(run("25 deg, unequal, yaw 30", [](SceneSpec& s) {
        s.left.positionXMm = 0, s.left.positionZMm = 4500;
        s.right.positionXMm = 2300, s.right.positionZMm = 5200;
        s.bar.yawDeg = 30;
    }));
}

TEST(MeasureSynth, BarNearTheHighBoard) {
    expectTargets(run("axis z 480", [](SceneSpec& s) { s.bar.heightMm = 480; }));
}

// A 60 mm bar is 12 px at half size (the edge windows meet in the middle), 20 mm at full size.
TEST(MeasureSynth, ThinBarAmongTheGlow) {
    expectTargets(run("diameter 60", [](SceneSpec& s) { s.bar.diameterMm = 60; }));
}

// Fails before the fix (edges interpolated across clipped pixels: +0.7 mm at full size).
TEST(MeasureSynth, PartlySaturatedBar) {
    // Still above the target at half size (0.58 mm RMS measured; 0.26 mm at full size).
    expectTargets(run("gain 1.5", [](SceneSpec& s) { s.sensor.exposureGain = 1.5; }), 2.0);
}

TEST(MeasureSynth, SteamAndTheHeadEntering) {
    // Above the target at half size (0.53 mm RMS measured): steam spoils whole profiles there.
    expectTargets(run("steam", [](SceneSpec& s) { s.steam.blobsPerFrame = 3; }), 2.0);
    // The head reaches the measuring section after a few frames: before that no valid pair, and
    // while the head is within ~0.4 m past the section too few profiles are left (not valid yet:
    // a known gap, docs/accuracy.md). Every valid pair must be right.
    const GeometryResult r = run("head", [](SceneSpec& s) { s.bar.headStartMm = -400, s.bar.speedMmPerS = 4000; }, 6);
    EXPECT_LT(r.withBar, r.pairs) << "the scene should start without the bar at the section";
    EXPECT_EQ(r.validWithoutBar, 0);
    EXPECT_GE(r.validWithBar, 1);
    EXPECT_LE(r.maxMm, kMaxTolMm);
}

// The true diameter does not use the registration: a pair whose Q_R is too low (here: no Q_R
// can pass) stays valid on the tangent-plane checks, with the planar diameter NaN and Q_R kept.
TEST(MeasureSynth, RegistrationDoesNotDecideValidity) {
    Geometry g;
    g.name = "across, Q_R never enough";
    g.spec = measuretest::scaledScene(kScale);
    g.pairs = 2;
    measure::MeasureOptions options;
    options.minAbsQr = 101.0;
    int checked = 0;
    const GeometryResult r = measuretest::runGeometry(g, options, &cache(), [&](int, const measuretest::PairOutcome& o) {
        if (!o.truthPresent) return;
        EXPECT_TRUE(o.m.valid) << o.m.invalidReason;
        EXPECT_TRUE(std::isnan(o.m.diameterPlanarMm));
        EXPECT_GT(std::abs(o.m.qr), 0.0) << "Q_R as computed";
        ++checked;
    });
    ASSERT_TRUE(r.error.empty()) << r.error;
    EXPECT_EQ(checked, r.withBar);
    EXPECT_EQ(r.planarNaN, r.validWithBar);
    expectTargets(r);
}

TEST(MeasureSynth, AlongTheBarIsFlaggedInvalid) {
    const GeometryResult r = run("along", [](SceneSpec& s) {
        s.left.positionXMm = 0, s.left.positionYMm = -1250;
        s.right.positionXMm = 0, s.right.positionYMm = 1250;
    }, 2, false);
    ASSERT_TRUE(r.error.empty()) << r.error;
    EXPECT_GT(r.withBar, 0);
    EXPECT_EQ(r.valid, 0) << "the silhouettes cannot fix size and distance: no number";
}

TEST(MeasureSynth, NoBarAndBrokenFramesAreInvalid) {
    const GeometryResult r = run("no bar", [](SceneSpec& s) { s.bar.absentFraction = 1.0; }, 2);
    ASSERT_TRUE(r.error.empty()) << r.error;
    EXPECT_EQ(r.withBar, 0);
    EXPECT_EQ(r.valid, 0);

    // A broken frame (all zeros, all saturated) gives invalid, not a number.
    SceneSpec spec = measuretest::scaledScene(kScale);
    synth::Renderer renderer(spec);
    const calib::ShotCalibration sc = measuretest::calibrateRendered(spec, renderer, &cache());
    ASSERT_TRUE(sc.ok()) << sc.error;
    const measure::MeasurementEngine engine(sc.calibration, measure::MeasureOptions{});
    const cv::Size size(spec.left.widthPx, spec.left.heightPx);
    const cv::Mat good = renderer.frame(Side::Left, synth::frameSchedule(spec, Side::Left)[0]);
    for (const cv::Mat& bad : {cv::Mat(cv::Mat::zeros(size, CV_8U)), cv::Mat(size, CV_8U, cv::Scalar(255))}) {
        measure::TrackState track;
        for (const auto& [l, rr] : {std::pair{bad, bad}, std::pair{good, bad}, std::pair{bad, good}}) {
            const measure::Measurement m = engine.measure(l, rr, track);
            EXPECT_FALSE(m.valid);
            EXPECT_FALSE(m.invalidReason.empty());
        }
    }
}

}  // namespace
}  // namespace hotgauge
