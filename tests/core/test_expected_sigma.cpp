// The expected sigma of a station (core/measure/expected_sigma.h) against the engine on rendered
// stations: it agrees with what measured pairs report, it is many times larger for a bar along
// the baseline, it grows as the bar turns towards it; and its nominal edge sigma is measured.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "core/measure/expected_sigma.h"
#include "tests/core/measure_synth_harness.h"

namespace hotgauge {
namespace {

constexpr double kSigmaScale = 0.5;  // half size, as tests/core/test_measure_synth.cpp
constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

measuretest::IntrinsicsCache& sigmaIntrinsicsCache() {
    static measuretest::IntrinsicsCache c;
    return c;
}

// A rendered station, calibrated from its own shots, and the bar's truth in the calibrated world.
struct SigmaStation {
    SceneSpec spec;
    calib::StationCalibration calibration;
    double barDirectionDeg = 0.0;  // in the low board's frame, [0, 180)
    double axisHeightMm = 0.0;     // world z
};

SigmaStation calibrated(const SceneSpec& spec, synth::Renderer& renderer) {
    SigmaStation st;
    st.spec = spec;
    const calib::ShotCalibration sc = measuretest::calibrateRendered(spec, renderer, &sigmaIntrinsicsCache());
    EXPECT_TRUE(sc.ok()) << sc.error;
    st.calibration = sc.calibration;
    const Pose lowToSynth = synth::trueBoardToWorld(spec, false);
    const Pose synthToCal = calib::lowBoardToWorld().compose(lowToSynth.inverse());
    const double yaw = spec.bar.yawDeg / kRadToDeg;
    const cv::Vec3d d = synthToCal.R * cv::Vec3d(std::sin(yaw), std::cos(yaw), 0.0);
    st.barDirectionDeg = std::fmod(std::atan2(d[1], d[0]) * kRadToDeg + 360.0, 180.0);
    st.axisHeightMm =
        synthToCal.toCamera(cv::Vec3d(spec.bar.axisXMm, spec.bar.axisYMm, spec.bar.heightMm))[2];
    return st;
}

measure::ExpectedSigma expectedAt(const SigmaStation& st, double directionDeg) {
    measure::ExpectedBar bar;
    bar.diameterMm = st.spec.bar.diameterMm;
    bar.axisHeightMm = st.axisHeightMm;
    bar.directionDeg = directionDeg;
    return measure::expectedSigma(st.calibration, measure::MeasureOptions{}, bar);
}

// The mean diameter and height sigma the engine reports over the valid ones of `pairs` pairs.
struct ReportedSigma {
    int valid = 0;
    double diameterSigmaMm = 0, heightSigmaMm = 0;
    double profiles = 0;  // used, both cameras
};
ReportedSigma measurePairs(const SigmaStation& st, synth::Renderer& renderer, int pairs) {
    const measure::MeasurementEngine engine(st.calibration, measure::MeasureOptions{});
    // expectedSigma works from the same point as the engine (computed apart, from the board).
    EXPECT_EQ(measure::measuringPoint(st.calibration), engine.measuringPointWorld());
    const auto left = synth::frameSchedule(st.spec, Side::Left);
    const auto right = synth::frameSchedule(st.spec, Side::Right);
    measure::TrackState track;
    ReportedSigma r;
    for (int i = 0; i < pairs; ++i) {
        const measure::Measurement m =
            engine.measure(renderer.frame(Side::Left, left[static_cast<size_t>(i)]),
                           renderer.frame(Side::Right, right[static_cast<size_t>(i)]), track);
        if (!m.valid) continue;
        ++r.valid;
        r.diameterSigmaMm += m.diameterSigmaMm;
        r.heightSigmaMm += m.heightSigmaMm;
        r.profiles += m.profiles;
    }
    if (r.valid) r.diameterSigmaMm /= r.valid, r.heightSigmaMm /= r.valid, r.profiles /= r.valid;
    return r;
}

SceneSpec halfSizeScene() {
    SceneSpec spec = measuretest::scaledScene(kSigmaScale);
    spec.timing.frames = 4;
    spec.timing.dropProbability = 0.0;
    return spec;
}

// The figure behind kNominalEdgeSigmaPx: the engine's edge fits (observeBar, the engine's profile
// options) on the default station's frames at full size, every profile along the bar in view. The
// root mean square, not the median: the tangent planes add the rays' variances.
TEST(ExpectedSigma, NominalEdgeSigmaIsTheDefaultStationsRms) {
    SceneSpec spec;
    spec.timing.frames = 2;
    spec.timing.dropProbability = 0.0;
    synth::Renderer renderer(spec);
    const measure::ProfileOptions po = measure::MeasureOptions{}.profiles;
    const std::vector<float> lut = measure::linearisationTable(CV_8U, 1.0);
    auto rmsOf = [](const std::vector<double>& v) {
        double ss = 0;
        for (double x : v) ss += x * x;
        return std::sqrt(ss / static_cast<double>(v.size()));
    };
    auto medianOf = [](std::vector<double> v) {
        std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
        return v[v.size() / 2];
    };
    std::vector<double> all;
    for (Side s : {Side::Left, Side::Right}) {
        for (const synth::FrameTime& when : synth::frameSchedule(spec, s)) {
            const cv::Mat frame = renderer.frame(s, when);
            const measure::BarObservation obs =
                measure::observeBar(measure::LinearView{frame, lut.data()}, po);
            ASSERT_TRUE(obs.found) << obs.why;
            std::vector<double> one;
            for (const measure::BarProfile& p : obs.profiles)
                if (p.ok)
                    for (const measure::EdgePoint& e : p.edge) one.push_back(e.positionSigmaPx);
            ASSERT_GT(one.size(), 40u);
            std::printf(
                "[ edges    ] %s frame %lld: position sigma RMS %.4f px, median %.4f, over %zu edges\n",
                sideName(s), static_cast<long long>(when.index), rmsOf(one), medianOf(one), one.size());
            all.insert(all.end(), one.begin(), one.end());
        }
    }
    std::printf("[ edges    ] all: position sigma RMS %.4f px, median %.4f (kNominalEdgeSigmaPx %.4f)\n",
                rmsOf(all), medianOf(all), measure::kNominalEdgeSigmaPx);
    EXPECT_NEAR(rmsOf(all) / measure::kNominalEdgeSigmaPx, 1.0, 0.1);
}

// On `spec`'s station, the expected sigma for its bar against the mean the engine reports for
// its pairs: within a factor 0.7 to 1.4, the diameter's and the height's.
void expectAgreesWithTheEngine(const SceneSpec& spec) {
    synth::Renderer renderer(spec);
    const SigmaStation st = calibrated(spec, renderer);
    ASSERT_FALSE(::testing::Test::HasFailure());
    const measure::ExpectedSigma e = expectedAt(st, st.barDirectionDeg);
    ASSERT_TRUE(e.ok);
    const ReportedSigma r = measurePairs(st, renderer, spec.timing.frames);
    ASSERT_GT(r.valid, 0);
    std::printf(
        "[ sigma    ] bar at %.1f deg, %d profiles: expected diameter %.4f height %.3f mm; reported (mean of "
        "%d, %.0f profiles) %.4f, %.3f mm; ratio %.2f, %.2f\n",
        st.barDirectionDeg, e.profiles[0] + e.profiles[1], e.diameterMm, e.heightMm, r.valid, r.profiles,
        r.diameterSigmaMm, r.heightSigmaMm, e.diameterMm / r.diameterSigmaMm, e.heightMm / r.heightSigmaMm);
    // The engine's profiles, as expectedSigma counts them (its spacing rule is the engine's).
    EXPECT_NEAR(r.profiles / (e.profiles[0] + e.profiles[1]), 1.0, 0.1);
    EXPECT_GE(e.diameterMm / r.diameterSigmaMm, 0.7);
    EXPECT_LE(e.diameterMm / r.diameterSigmaMm, 1.4);
    EXPECT_GE(e.heightMm / r.heightSigmaMm, 0.7);
    EXPECT_LE(e.heightMm / r.heightSigmaMm, 1.4);
}

// The default station: the baseline across the bar.
TEST(ExpectedSigma, AgreesWithTheEngineAcrossTheBaseline) { expectAgreesWithTheEngine(halfSizeScene()); }

// The model follows the geometry, not only the default: the baseline 25 degrees off the bar.
TEST(ExpectedSigma, AgreesWithTheEngineOnABaselineNearTheBar) {
    SceneSpec spec = halfSizeScene();
    spec.bar.yawDeg = 65.0;  // the baseline is world x
    expectAgreesWithTheEngine(spec);
}

// The baseline's direction in the low board's frame, [0, 180): from the left camera to the right.
double baselineDeg(const calib::StationCalibration& cal) {
    const cv::Vec3d b = cal.camera(Side::Right).centreWorldMm() - cal.camera(Side::Left).centreWorldMm();
    return std::fmod(std::atan2(b[1], b[0]) * kRadToDeg + 360.0, 180.0);
}

// From across the baseline to along it the height's expected sigma only grows, on both sides, and
// the diameter's grows near the baseline; along it the silhouettes cannot fix size and distance:
// no number at all, or an absurd one, thousands of times the one across.
TEST(ExpectedSigma, GrowsAsTheBarTurnsTowardsTheBaseline) {
    const SceneSpec spec = halfSizeScene();
    synth::Renderer renderer(spec);
    const SigmaStation st = calibrated(spec, renderer);
    ASSERT_FALSE(HasFailure());
    const double baseline = baselineDeg(st.calibration);
    const measure::ExpectedSigma across = expectedAt(st, std::fmod(baseline + 90.0, 180.0));
    ASSERT_TRUE(across.ok);
    const measure::ExpectedSigma along = expectedAt(st, baseline);
    EXPECT_TRUE(!along.ok || along.diameterMm > 1000.0 * across.diameterMm) << along.diameterMm;
    EXPECT_TRUE(!along.ok || along.heightMm > 1000.0 * across.heightMm) << along.heightMm;
    std::printf(
        "[ sigma    ] baseline at %.1f deg; across it diameter %.4f height %.3f mm, along it %.1f, %.0f mm\n",
        baseline, across.diameterMm, across.heightMm, along.diameterMm, along.heightMm);
    for (double sign : {-1.0, 1.0}) {
        double previous = 0.0;
        for (double offDeg = 0.0; offDeg <= 88.0; offDeg += 4.0) {
            const double direction = std::fmod(baseline + 90.0 + sign * offDeg + 180.0, 180.0);
            const measure::ExpectedSigma e = expectedAt(st, direction);
            ASSERT_TRUE(e.ok) << direction;
            EXPECT_GT(e.heightMm, previous) << offDeg << " deg off across, sign " << sign;
            previous = e.heightMm;
        }
        // Away from the baseline the diameter's is nearly flat, and it is not symmetric about the
        // direction across it: fitCylinderToTangentPlanes sets each plane's line in the cross-section
        // as through the world origin's section, so a plane's twist about its mean ray adds
        // (n . a)(a . reference) (the default station at full size, symmetric about 90: 0.023 mm at
        // 60 deg, 0.040 mm at 120 deg, docs/calibration.md). Near the baseline it grows regardless.
        previous = across.diameterMm;
        for (double offDeg : {10.0, 5.0, 2.0}) {
            const double direction = std::fmod(baseline + sign * offDeg + 180.0, 180.0);
            const measure::ExpectedSigma e = expectedAt(st, direction);
            ASSERT_TRUE(e.ok) << direction;
            EXPECT_GT(e.diameterMm, previous) << offDeg << " deg off the baseline, sign " << sign;
            previous = e.diameterMm;
        }
    }
}

}  // namespace
}  // namespace hotgauge
