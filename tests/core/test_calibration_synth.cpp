// Calibration end to end on rendered shots of the synthetic station, against its ground truth.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <memory>

#include "core/calibration.h"
#include "core/calibration_shots.h"
#include "core/synth/scene.h"
#include "tests/core/measure_synth_harness.h"

namespace hotgauge {
namespace {

// What one run of the whole calibration measured against the truth of its scene.
struct SynthRun {
    bool ok = false;
    std::string error;
    calib::StationCalibration cal;
    std::array<calib::IntrinsicsResult, 2> intrinsics;
    std::array<CameraModel, 2> truth;
    double worstBoardCornerPx = 0;  // detected board-shot corners vs the true projection
    double seconds = 0;
};

SceneSpec sceneOf(cv::Size size, double focalPx) {
    SceneSpec spec;
    for (SynthCameraSpec* c : {&spec.left, &spec.right}) {
        c->widthPx = size.width;
        c->heightPx = size.height;
        c->focalPx = focalPx;
    }
    // Off-centre principal points, so a calibration that assumed the centre would fail.
    spec.left.principalOffsetXPx = 0.004 * size.width;
    spec.left.principalOffsetYPx = -0.005 * size.height;
    spec.right.principalOffsetXPx = -0.003 * size.width;
    spec.right.principalOffsetYPx = 0.004 * size.height;
    spec.calibration.boardYawDeg = 12.0;
    spec.calibration.boardCentreXMm = 40.0;
    return spec;
}

SynthRun runOn(const SceneSpec& spec) {
    SynthRun run;
    const auto t0 = std::chrono::steady_clock::now();
    for (Side s : {Side::Left, Side::Right})
        run.truth[static_cast<size_t>(sideIndex(s))] = synth::trueCamera(spec, s);
    synth::Renderer renderer(spec);
    const calib::ShotCalibration sc = measuretest::calibrateRendered(spec, renderer, nullptr);
    if (!sc.ok()) {
        run.error = sc.error;
        return run;
    }
    run.cal = sc.calibration;
    for (Side s : {Side::Left, Side::Right}) {
        const size_t k = static_cast<size_t>(sideIndex(s));
        const calib::CameraCalibration& c = run.cal.camera(s);
        run.intrinsics[k].intrinsics = c.intrinsics;
        run.intrinsics[k].rmsPx = c.intrinsicsRmsPx;
        run.intrinsics[k].used = c.viewsUsed;
        // Detected board-shot corners against the true projection.
        const std::vector<cv::Point3f> obj = calib::boardObjectPoints(spec.board);
        for (bool high : {false, true}) {
            const Pose b2w = synth::trueBoardToWorld(spec, high);
            const auto& det = (high ? c.high : c.low).cornersPx;
            for (size_t i = 0; i < obj.size(); ++i) {
                const cv::Point2d p =
                    run.truth[k].project(b2w.toCamera(cv::Vec3d(obj[i].x, obj[i].y, obj[i].z)));
                run.worstBoardCornerPx = std::max(run.worstBoardCornerPx, cv::norm(det[i] - p));
            }
        }
    }
    run.ok = true;
    run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return run;
}

// Tolerances in mm scale with the ground resolution: at 1352 px a pixel is 5 mm on the table.
void checkAgainstTruth(const SceneSpec& spec, const SynthRun& run, double centreTolMm) {
    const double mmPerPx = 5000.0 / spec.left.focalPx;
    ASSERT_TRUE(run.ok) << run.error;
    const Pose lowToSynth = synth::trueBoardToWorld(spec, false);
    auto toCalibrated = [&](const cv::Vec3d& x) {
        return calib::lowBoardToWorld().toCamera(lowToSynth.inverse().toCamera(x));
    };
    for (Side s : {Side::Left, Side::Right}) {
        const size_t k = static_cast<size_t>(sideIndex(s));
        const Intrinsics& t = run.truth[k].intrinsics;
        const Intrinsics& g = run.intrinsics[k].intrinsics;
        const double efx = 100 * (g.fxPx - t.fxPx) / t.fxPx, efy = 100 * (g.fyPx - t.fyPx) / t.fyPx;
        const double ecx = 100 * (g.cxPx - t.cxPx) / t.cxPx, ecy = 100 * (g.cyPx - t.cyPx) / t.cyPx;
        const cv::Vec3d want = toCalibrated(run.truth[k].centreWorld());
        const cv::Vec3d got = run.cal.camera(s).centreWorldMm();
        std::printf(
            "[ measured ] %dx%d %s: fx %+.3f%% fy %+.3f%% cx %+.3f%% cy %+.3f%%, RMS %.3f px (%zu views), "
            "centre error %.2f mm (%+.2f, %+.2f, %+.2f)\n",
            t.imageSize.width, t.imageSize.height, sideName(s), efx, efy, ecx, ecy, run.intrinsics[k].rmsPx,
            run.intrinsics[k].used.size(), cv::norm(got - want), got[0] - want[0], got[1] - want[1],
            got[2] - want[2]);
        EXPECT_LT(std::abs(efx), 0.3);
        EXPECT_LT(std::abs(efy), 0.3);
        EXPECT_LT(std::abs(ecx), 0.3);
        EXPECT_LT(std::abs(ecy), 0.3);
        EXPECT_LE(run.intrinsics[k].rmsPx, 0.2);
        EXPECT_GE(run.intrinsics[k].used.size(), 12u) << "views lost to detection or outlier rejection";
        EXPECT_LT(cv::norm(got - want), centreTolMm) << sideName(s);
        EXPECT_LE(run.cal.camera(s).low.rmsPx, 0.2);
        EXPECT_LE(run.cal.camera(s).high.rmsPx, 0.2);
    }
    const double wantHigh = spec.calibration.highBoardZMm - spec.calibration.lowBoardZMm;
    std::printf(
        "[ measured ] high board %.3f mm (truth %.1f), tilt %.4f deg, left/right agree %.3f mm, station RMS "
        "%.3f px, worst board corner %.3f px, %.1f s\n",
        run.cal.highBoardHeightMm, wantHigh, run.cal.highBoardTiltDeg, run.cal.highLeftRightMaxMm,
        run.cal.stationRmsPx, run.worstBoardCornerPx, run.seconds);
    EXPECT_NEAR(run.cal.highBoardHeightMm, wantHigh, 1.0);
    EXPECT_LT(run.cal.highBoardTiltDeg, 0.1);
    EXPECT_LT(run.cal.highLeftRightMaxMm, 1.2 * mmPerPx);  // each camera alone, about a pixel
    EXPECT_LT(run.worstBoardCornerPx, 0.3) << "corner order or subpixel accuracy";
    EXPECT_TRUE(run.cal.warnings.empty());
    // The high board's corners where the truth has them, in the calibrated world.
    const Pose highToSynth = synth::trueBoardToWorld(spec, true);
    double worst = 0;
    for (const cv::Point3f& p : calib::boardObjectPoints(spec.board)) {
        const cv::Vec3d X(p.x, p.y, p.z);
        worst = std::max(
            worst, cv::norm(run.cal.highBoardToWorld.toCamera(X) - toCalibrated(highToSynth.toCamera(X))));
    }
    EXPECT_LT(worst, 2.0);
}

TEST(CalibSynth, HalfSizeStationMatchesTruth) {
    const SceneSpec spec = sceneOf({1352, 760}, 1000.0);
    checkAgainstTruth(spec, runOn(spec), 6.0);
}

// The right camera mounted upside down and the board turned on the table: the corner order must
// still come out the same in both cameras (else the station fit would fail or put a camera
// below the board).
TEST(CalibSynth, UpsideDownCameraAndTurnedBoard) {
    SceneSpec spec = sceneOf({1352, 760}, 1000.0);
    spec.right.rollDeg = 180.0;
    spec.calibration.boardYawDeg = 200.0;
    checkAgainstTruth(spec, runOn(spec), 6.0);
}

TEST(CalibSynth, FullSizeStationMatchesTruth) {
    const SceneSpec spec = sceneOf({2704, 1520}, 2000.0);
    checkAgainstTruth(spec, runOn(spec), 4.0);
}

}  // namespace
}  // namespace hotgauge
