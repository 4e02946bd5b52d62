// The measurement engine end to end on rendered stations (half-size 1352x760, focal scaled, a
// few pairs each), against the synthetic truth: the accuracy targets, the degenerate
// baseline along the bar flagged invalid, frames without a bar and broken frames invalid.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "tests/core/measure_synth_harness.h"
#include "tests/support/fft_fusion_reference.h"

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

GeometryResult run(const std::string& name, void (*edit)(SceneSpec&), int pairs = 3,
                   bool expectValid = true) {
    Geometry g;
    g.name = name;
    g.spec = measuretest::scaledScene(kScale);
    edit(g.spec);
    g.pairs = pairs;
    g.expectValid = expectValid;
    const GeometryResult r = measuretest::runGeometry(g, measure::MeasureOptions{}, &cache());
    std::printf(
        "[ measured ] %-28s pairs %d bar %d valid %d: RMS %.3f max %.3f planar %+.3f height %.3f mm, "
        "%.1f ms/pair, %.1f s\n",
        name.c_str(), r.pairs, r.withBar, r.valid, r.rmsMm, r.maxMm, r.planarRmsMm, r.heightMaxMm,
        r.measureMs, r.totalS);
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
    // The viewing angle inflates the planar width by ~D/cos(theta) (docs/physics.md, "Viewing angle"): +3 %.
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
    // The head reaches the measuring section after a few frames (133 mm per frame): before that
    // no valid pair, and until the profiles reach MeasureOptions::minBracketFraction x 400 mm past the
    // section (the head ~0.3 m past it: the end margin is a bar width) the pair is refused, not sized from
    // extrapolated tangent planes (0.87 mm off at full size before). Every valid pair must be right, the
    // first ones too, in diameter and in height.
    const GeometryResult r = run(
        "head", [](SceneSpec& s) { s.bar.headStartMm = -400, s.bar.speedMmPerS = 4000; }, 8);
    EXPECT_LT(r.withBar, r.pairs) << "the scene should start without the bar at the section";
    EXPECT_EQ(r.validWithoutBar, 0);
    EXPECT_GE(r.validWithBar, 2);
    int unbracketed = 0;
    for (const auto& [why, n] : r.invalidReasons)
        if (why.find("do not reach past the measuring section on both sides") != std::string::npos)
            unbracketed += n;
    EXPECT_GE(unbracketed, 1) << "a pair with the head just past the section is refused";
    EXPECT_LE(r.maxMm, kMaxTolMm);
    EXPECT_LE(r.heightMaxMm, kHeightTolMm);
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
    const GeometryResult r =
        measuretest::runGeometry(g, options, &cache(), [&](int, const measuretest::PairOutcome& o) {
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
    const GeometryResult r = run(
        "along",
        [](SceneSpec& s) {
            s.left.positionXMm = 0, s.left.positionYMm = -1250;
            s.right.positionXMm = 0, s.right.positionYMm = 1250;
        },
        2, false);
    ASSERT_TRUE(r.error.empty()) << r.error;
    EXPECT_GT(r.withBar, 0);
    EXPECT_EQ(r.valid, 0) << "the silhouettes cannot fix size and distance: no number";
    ASSERT_FALSE(r.invalidReasons.empty());
    for (const auto& [why, n] : r.invalidReasons)
        EXPECT_NE(why.find("the cameras' geometry does not fix the size"), std::string::npos) << why;
}

TEST(MeasureSynth, EveryDiameterCarriesAnHonestUncertainty) {
    // The bar moving between pairs (15 mm across, 10 mm up, the pairs half a second apart, both
    // exposures at once), so that each pair draws its pixel phases afresh: bench_accuracy
    // --uncertainty's Monte Carlo in small. 16 pairs fix an RMS to about +-18 %: the reported sigma
    // within 0.6-1.6 of the observed RMS, and no error beyond 4 sigma. At full size: at half size
    // the edges come out 0.02 px inwards on every pair (-0.12 mm on the diameter, sigma 0.08),
    // a bias of the edge model the sigma does not hold (docs/accuracy.md, "Uncertainty").
    int beyond = 0, checked = 0;
    Geometry g;
    g.name = "moving bar";
    g.spec.bar.lateralJitterMm = 15.0, g.spec.bar.heightJitterMm = 10.0;
    g.spec.timing.fps = 2.0, g.spec.timing.rightOffsetMs = 0.0, g.spec.timing.rightDriftPpm = 0.0;
    g.pairs = 16;
    const GeometryResult r = measuretest::runGeometry(
        g, measure::MeasureOptions{}, &cache(), [&](int, const measuretest::PairOutcome& o) {
            if (!o.m.valid || !o.truthPresent) return;
            ++checked;
            beyond += std::abs(o.m.diameterMm - o.truthDiameterMm) > 4.0 * o.m.diameterSigmaMm;
            EXPECT_GT(o.m.heightSigmaMm, 0.0);
        });
    ASSERT_TRUE(r.error.empty()) << r.error;
    std::printf("[ measured ] moving bar: RMS %.3f sigma %.3f (ratio %.2f), height RMS %.3f sigma %.3f\n",
                r.rmsMm, r.sigmaMm, r.sigmaRatio(), r.heightRmsMm, r.heightSigmaMm);
    EXPECT_EQ(checked, r.withBar);
    EXPECT_EQ(beyond, 0);
    EXPECT_GT(r.sigmaRatio(), 0.6);
    EXPECT_LT(r.sigmaRatio(), 1.6);
}

TEST(MeasureSynth, NoBarAndBrokenFramesAreInvalid) {
    const GeometryResult r = run(
        "no bar", [](SceneSpec& s) { s.bar.absentFraction = 1.0; }, 2);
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

// The engine fuses with fusion::FftFuser (FFTW, the DCT of the band, planned once per band size
// and PairWork); the paper's mirrored cv::dft fusion (testsupport::fuseFftReference) is the reference. The
// fused band feeds the planar diameter only.
TEST(MeasureSynth, FftFuserFusionGivesThePlanarDiameterOfTheMirroredDft) {
    SceneSpec spec = measuretest::scaledScene(kScale);
    synth::Renderer renderer(spec);
    const calib::ShotCalibration sc = measuretest::calibrateRendered(spec, renderer, &cache());
    ASSERT_TRUE(sc.ok()) << sc.error;
    const measure::MeasurementEngine engine(sc.calibration, measure::MeasureOptions{});
    measure::TrackState track, trackRef;
    measure::PairWork work, ref;
    for (int i = 0; i < 3; ++i) {
        const cv::Mat l =
            renderer.frame(Side::Left, synth::frameSchedule(spec, Side::Left)[static_cast<size_t>(i)]);
        const cv::Mat r =
            renderer.frame(Side::Right, synth::frameSchedule(spec, Side::Right)[static_cast<size_t>(i)]);
        engine.observePair(l, r, track, work);
        engine.registerBand(l, r, track.board, work);
        engine.fusePair(work);
        engine.sizePair(work);
        engine.observePair(l, r, trackRef, ref);
        engine.registerBand(l, r, trackRef.board, ref);
        ASSERT_TRUE(ref.haveBand);
        testsupport::fuseFftReference(ref.band[0], ref.band[1], ref.fused);
        cv::Mat diff;
        cv::absdiff(work.fused, ref.fused, diff);
        double worst = 0;
        cv::minMaxLoc(diff, nullptr, &worst);
        EXPECT_LT(worst, 5e-4) << "pair " << i;  // float rounding of two different transforms (~1e-4)
        ref.fuser.reset();
        engine.sizePair(ref);
        ASSERT_TRUE(work.m.valid && ref.m.valid);
        EXPECT_EQ(work.m.diameterMm, ref.m.diameterMm);  // the true diameter does not use the band
        EXPECT_NEAR(work.m.diameterPlanarMm, ref.m.diameterPlanarMm, 0.005) << "pair " << i;
    }
    // Planned once for the band's size and kept by the PairWork.
    ASSERT_TRUE(work.fuser);
    EXPECT_EQ(work.fuser->size(), work.band[0].size());
}

// With an edge-map detector configured (measurement.srf_model_file loads a structured forest
// into MeasureOptions::edgeMap), the planar method's edges in the fused band are the map's peaks.
// The pretrained forest cannot be had here; a gradient-magnitude map stands in for it.
class GradientEdgeMap final : public measure::EdgeMapDetector {
  public:
    void edgeMap(const cv::Mat& linear, cv::Mat& strength) const override {
        EXPECT_EQ(linear.type(), CV_32F);
        double lo = 0, hi = 0;
        cv::minMaxLoc(linear, &lo, &hi);
        EXPECT_GE(lo, 0.0);  // the forest's input range
        EXPECT_LE(hi, 1.0);
        cv::Mat gx, gy;
        cv::Sobel(linear, gx, CV_32F, 1, 0);
        cv::Sobel(linear, gy, CV_32F, 0, 1);
        cv::magnitude(gx, gy, strength);
        ++calls;
    }
    mutable std::atomic<int> calls{0};
};

TEST(MeasureSynth, ConfiguredEdgeMapLocatesThePlanarEdges) {
    SceneSpec spec = measuretest::scaledScene(kScale);
    spec.bar.limbDarkening = 0.0;  // a gradient peak is unbiased only on a flat-topped bar
    synth::Renderer renderer(spec);
    const calib::ShotCalibration sc = measuretest::calibrateRendered(spec, renderer, &cache());
    ASSERT_TRUE(sc.ok()) << sc.error;
    measure::MeasureOptions withMap;
    const auto detector = std::make_shared<GradientEdgeMap>();
    withMap.edgeMap = detector;
    const measure::MeasurementEngine plain(sc.calibration, measure::MeasureOptions{}),
        mapped(sc.calibration, withMap);
    measure::TrackState t0, t1;
    for (int i = 0; i < 2; ++i) {
        const cv::Mat l =
            renderer.frame(Side::Left, synth::frameSchedule(spec, Side::Left)[static_cast<size_t>(i)]);
        const cv::Mat r =
            renderer.frame(Side::Right, synth::frameSchedule(spec, Side::Right)[static_cast<size_t>(i)]);
        const measure::Measurement a = plain.measure(l, r, t0), b = mapped.measure(l, r, t1);
        ASSERT_TRUE(a.valid && b.valid) << b.invalidReason;
        EXPECT_EQ(a.diameterMm, b.diameterMm);  // the true diameter comes from the frames' own edges
        ASSERT_TRUE(std::isfinite(b.diameterPlanarMm));
        EXPECT_NE(a.diameterPlanarMm, b.diameterPlanarMm);  // the map's edges, not the fitted ones
        // A gradient peak of a blurred step is where the fitted edge is, to a tenth of a pixel or
        // so (~0.5 mm at half size) on each side.
        EXPECT_NEAR(b.diameterPlanarMm, a.diameterPlanarMm, 1.5) << "pair " << i;
    }
    EXPECT_EQ(detector->calls.load(), 2);
}

}  // namespace
}  // namespace hotgauge
