// Synthetic scene behaviour: determinism, radiometry (saturation, 16 bit, gamma, noise), the bar
// head entering, timing (drops, offset, drift, jitter) and the calibration boards' detectability.
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "core/synth/geometry.h"
#include "core/synth/renderer.h"
#include "core/synth/scene.h"

namespace hotgauge::synth {
namespace {

SceneSpec smallScene(int width = 676, int height = 380) {
    SceneSpec s;
    synth::resizeCameras(s, width, height);
    return s;
}

SceneSpec quietScene(int width = 676, int height = 380) {
    SceneSpec s = smallScene(width, height);
    s.sensor.fullWellElectrons = 0;
    s.sensor.readNoiseFraction = 0;
    s.bar.limbDarkening = 0;
    s.bar.scaleContrast = 0;
    s.floor.glow = 0;
    s.floor.rollerWidthMm = 0;
    return s;
}

cv::Point projectedAxis(const Renderer& r, Side side, const BarState& bar, double sMm) {
    const cv::Point2d p = r.camera(side).project(bar.pointAt(sMm));
    return {static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y))};
}

TEST(SynthScene, SameSeedSameImageAnyThreadCount) {
    SceneSpec spec = smallScene();
    spec.steam.blobsPerFrame = 3;
    spec.bar.speedMmPerS = 1500;
    const FrameTime when{3, 0.1, 0};
    Renderer a(spec), b(spec);
    const cv::Mat ia = a.frame(Side::Right, when);
    const int threads = cv::getNumThreads();
    cv::setNumThreads(1);
    const cv::Mat ib = b.frame(Side::Right, when);
    cv::setNumThreads(threads);
    EXPECT_EQ(cv::norm(ia, ib, cv::NORM_INF), 0.0);
    spec.seed = 2;
    Renderer c(spec);
    EXPECT_GT(cv::norm(ia, c.frame(Side::Right, when), cv::NORM_L1), 0.0);
}

TEST(SynthScene, ExposureSaturatesTheBarAtFullScale) {
    SceneSpec spec = quietScene();
    spec.sensor.exposureGain = 2.0 / spec.bar.radiance;
    Renderer r(spec);
    const Exposure ex = recordingExposure(spec, 0);
    const cv::Mat img = r.image(Side::Left, ex, 1);
    ASSERT_EQ(img.type(), CV_8U);
    const cv::Point c = projectedAxis(r, Side::Left, ex.bar, 0);
    EXPECT_EQ(img.at<std::uint8_t>(c), 255);
    double mx = 0;
    cv::minMaxLoc(img, nullptr, &mx);
    EXPECT_EQ(mx, 255);
    EXPECT_NEAR(img.at<std::uint8_t>(5, 5), std::lround(spec.floor.radiance * spec.sensor.exposureGain * 255),
                1);
}

TEST(SynthScene, SixteenBitAndGammaResponse) {
    SceneSpec spec = quietScene();
    spec.sensor.bitDepth = 16;
    Renderer r(spec);
    const Exposure ex = recordingExposure(spec, 0);
    const cv::Mat img = r.image(Side::Left, ex, 1);
    ASSERT_EQ(img.type(), CV_16U);
    const cv::Point c = projectedAxis(r, Side::Left, ex.bar, 0);
    EXPECT_NEAR(img.at<std::uint16_t>(c), 0.8 * 65535, 2);
    EXPECT_NEAR(img.at<std::uint16_t>(5, 5), 0.04 * 65535, 2);

    spec.sensor.bitDepth = 8;
    spec.sensor.gamma = 2.2;
    Renderer g(spec);
    const cv::Mat ig = g.image(Side::Left, ex, 1);
    EXPECT_NEAR(ig.at<std::uint8_t>(5, 5), std::pow(0.04, 1 / 2.2) * 255, 1);
    EXPECT_NEAR(ig.at<std::uint8_t>(c), std::pow(0.8, 1 / 2.2) * 255, 1);
}

TEST(SynthScene, SensorNoiseHasTheStatedSpread) {
    SensorSpec sensor;
    sensor.bitDepth = 16;
    sensor.fullWellElectrons = 10000;
    sensor.readNoiseFraction = 0.002;
    const cv::Mat flat(400, 400, CV_32F, cv::Scalar(0.5));
    const cv::Mat img = applySensor(flat, sensor, 9);
    cv::Scalar mean, sd;
    cv::meanStdDev(img, mean, sd);
    const double expected = std::sqrt(0.5 / 10000 + 0.002 * 0.002) * 65535;
    EXPECT_NEAR(mean[0], 0.5 * 65535, 5);
    EXPECT_NEAR(sd[0], expected, 0.03 * expected);
    EXPECT_EQ(cv::norm(img, applySensor(flat, sensor, 9), cv::NORM_INF), 0.0);
}

TEST(SynthScene, LimbDarkeningGlowAndBlurAreVisible) {
    SceneSpec spec = smallScene();
    spec.sensor.fullWellElectrons = 0;
    spec.sensor.readNoiseFraction = 0;
    spec.sensor.bitDepth = 16;
    spec.bar.scaleContrast = 0;
    Renderer r(spec);
    const Exposure ex = recordingExposure(spec, 0);
    const cv::Mat rad = r.radiance(Side::Left, ex);
    const int y = rad.rows / 2;
    const RowSilhouette s = silhouetteOnRow(r.camera(Side::Left), ex.bar, y);
    ASSERT_TRUE(s.found);
    const double mid = rad.at<float>(y, static_cast<int>(0.5 * (s.leftPx + s.rightPx)));
    const double nearLimb = rad.at<float>(y, static_cast<int>(std::ceil(s.leftPx)) + 1);
    EXPECT_NEAR(mid, spec.bar.radiance, 0.02);
    EXPECT_LT(nearLimb, mid - 0.05);
    // The floor is brighter next to the bar than far from it.
    const double nextTo = rad.at<float>(y, static_cast<int>(s.leftPx) - 6);
    const double far = rad.at<float>(y, 3);
    EXPECT_GT(nextTo, far + 0.03);
    EXPECT_GT(r.supersampledPixels(), 0);
}

TEST(SynthScene, SteamHidesEdgesAndIsTheSameForBothCameras) {
    SceneSpec spec = smallScene();
    spec.steam.blobsPerFrame = 4;
    const auto a = steamAt(spec, 0.2), b = steamAt(spec, 0.2);
    ASSERT_EQ(a.size(), 4u);
    for (size_t k = 0; k < a.size(); ++k) EXPECT_EQ(a[k].centreMm, b[k].centreMm);
    Exposure withSteam = recordingExposure(spec, 0.2), without = withSteam;
    without.steam.clear();
    Renderer r(spec);
    const cv::Mat d = cv::abs(r.radiance(Side::Left, withSteam) - r.radiance(Side::Left, without));
    EXPECT_GT(cv::countNonZero(d > 0.01), 100);
}

TEST(SynthScene, HeadEntersAndTruthFollowsIt) {
    SceneSpec spec = quietScene();
    spec.bar.headStartMm = -2000;
    spec.bar.speedMmPerS = 2000;
    spec.bar.lengthMm = 20000;
    const CameraModel left = trueCamera(spec, Side::Left);
    EXPECT_NEAR(barStateAt(spec, 0.5).headMm, -1000, 1e-9);
    EXPECT_FALSE(truthAt(spec, 0.99, left).present);
    EXPECT_TRUE(truthAt(spec, 1.01, left).present);
    const Truth t = truthAt(spec, 1.5, left);
    EXPECT_NEAR(t.diameterMm, 190, 1e-9);
    EXPECT_NEAR(t.axisPointMm[1], 0, 1e-9);
    EXPECT_NEAR(t.axisPointMm[2], 250, 1e-9);
    // In the image at t = 0.8 (head at -400 mm) the bar ends at the head.
    Renderer r(spec);
    const Exposure ex = recordingExposure(spec, 0.8);
    const cv::Mat img = r.image(Side::Left, ex, 1);
    const std::uint8_t behind = img.at<std::uint8_t>(projectedAxis(r, Side::Left, ex.bar, -600));
    const std::uint8_t ahead = img.at<std::uint8_t>(projectedAxis(r, Side::Left, ex.bar, -200));
    EXPECT_NEAR(behind, 0.8 * 255, 2);
    EXPECT_NEAR(ahead, 0.04 * 255, 2);
    // Before the head arrives nothing glows at the station.
    const Exposure early = recordingExposure(spec, 0.0);
    EXPECT_NEAR(r.image(Side::Left, early, 1).at<std::uint8_t>(projectedAxis(r, Side::Left, early.bar, 0)),
                0.04 * 255, 2);
}

TEST(SynthScene, GapsAndTaperInTheTruth) {
    SceneSpec spec = quietScene();
    spec.bar.absentFraction = 0.5;
    spec.timing.frames = 400;
    const CameraModel left = trueCamera(spec, Side::Left);
    int present = 0;
    for (const FrameTime& f : frameSchedule(spec, Side::Left))
        present += truthAt(spec, f.exposureS, left).present;
    EXPECT_GT(present, 100);
    EXPECT_LT(present, 300);
    spec.bar.absentFraction = 0;
    spec.bar.taperMmPerM = 2.0;
    spec.bar.speedMmPerS = 1000;
    spec.calibration.boardCentreYMm = 500;
    // Station at s = 500; after 1 s the material that was at s = -500 is there.
    EXPECT_NEAR(truthAt(spec, 1.0, left).diameterMm, 190 - 1.0, 1e-9);
    EXPECT_NEAR(truthAt(spec, 0.0, left).diameterMm, 190 + 1.0, 1e-9);
}

TEST(SynthScene, TimingDropsOffsetDriftAndJitter) {
    SceneSpec spec;
    spec.timing.frames = 1000;
    spec.timing.dropProbability = 0.1;
    spec.timing.rightOffsetMs = 4.0;
    spec.timing.rightDriftPpm = 50;
    spec.timing.timestampJitterUs = 100;
    for (Side side : {Side::Left, Side::Right}) {
        const auto frames = frameSchedule(spec, side);
        EXPECT_GT(frames.size(), 850u);
        EXPECT_LT(frames.size(), 950u);
        for (size_t k = 1; k < frames.size(); ++k) {
            EXPECT_GT(frames[k].index, frames[k - 1].index);
            EXPECT_GT(frames[k].monoNs, frames[k - 1].monoNs);
        }
        double sum2 = 0;
        for (const FrameTime& f : frames) {
            const double nominal = side == Side::Left ? f.index / 30.0 : 0.004 + f.index / 30.0 * (1 + 50e-6);
            EXPECT_NEAR(f.exposureS, nominal, 1e-12);
            const double errNs = f.monoNs - (spec.timing.startNs + nominal * 1e9);
            EXPECT_LT(std::abs(errNs), 6 * 100e3);
            sum2 += errNs * errNs;
        }
        EXPECT_NEAR(std::sqrt(sum2 / frames.size()), 100e3, 10e3);
    }
    // Left and right drop different frames.
    const auto l = frameSchedule(spec, Side::Left), r = frameSchedule(spec, Side::Right);
    bool differ = l.size() != r.size();
    for (size_t k = 0; !differ && k < l.size(); ++k) differ = l[k].index != r[k].index;
    EXPECT_TRUE(differ);
}

TEST(SynthScene, BoardFrameFollowsTheContract) {
    const SceneSpec spec;
    const Pose p = trueBoardToWorld(spec, true);
    const cv::Vec3d z = p.R * cv::Vec3d(0, 0, 1);
    EXPECT_NEAR(z[2], -1.0, 1e-12);  // into the board, away from the cameras above
    EXPECT_NEAR(cv::determinant(cv::Mat(p.R)), 1.0, 1e-12);
    const cv::Vec3d centre = p.R * cv::Vec3d(4 * 80, 2.5 * 80, 0) + p.t;
    EXPECT_NEAR(cv::norm(centre - cv::Vec3d(0, 0, 500)), 0.0, 1e-9);
    // Corner 0's outer square (board x, y in [-80, 0]) is black, the opposite corner's is white.
    Exposure ex = boardExposure(p);
    const cv::Vec3d eye(0, 0, 5000);
    auto at = [&](double bx, double by) {
        return traceRay(spec, ex, eye, p.R * cv::Vec3d(bx, by, 0) + p.t - eye).id;
    };
    EXPECT_EQ(at(-40, -40), 6u);
    EXPECT_EQ(at(9 * 80 - 40, 6 * 80 - 40), 7u);
    EXPECT_EQ(at(40, -40), 7u);
}

// Corners found in an image vs. the projections of the true board corners.
double worstCornerErrorPx(const cv::Mat& img, const CameraModel& cam, const Pose& boardToWorld,
                          const BoardSpec& b, double* corner0Err) {
    std::vector<cv::Point2f> found;
    const cv::Size pattern(b.innerCornersX, b.innerCornersY);
    if (!cv::findChessboardCorners(img, pattern, found,
                                   cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE))
        return -1;
    cv::cornerSubPix(img, found, cv::Size(5, 5), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-4));
    double worst = 0;
    for (int j = 0; j < b.innerCornersY; ++j) {
        for (int i = 0; i < b.innerCornersX; ++i) {
            const cv::Point2d p =
                cam.project(boardToWorld.R * cv::Vec3d(i * b.squareMm, j * b.squareMm, 0) + boardToWorld.t);
            double best = 1e9;
            for (const cv::Point2f& f : found) best = std::min(best, std::hypot(f.x - p.x, f.y - p.y));
            worst = std::max(worst, best);
            if (i == 0 && j == 0 && corner0Err) *corner0Err = best;
        }
    }
    return worst;
}

TEST(SynthScene, BoardShotsAreDetectedWhereTheTruthSays) {
    const SceneSpec spec = smallScene(1352, 760);
    Renderer r(spec);
    for (bool high : {false, true}) {
        for (Side side : {Side::Left, Side::Right}) {
            const cv::Mat img = r.boardShot(high, side);
            double c0 = 1e9;
            const double worst =
                worstCornerErrorPx(img, r.camera(side), trueBoardToWorld(spec, high), spec.board, &c0);
            ASSERT_GE(worst, 0) << "board not found: " << (high ? "high " : "low ") << sideName(side);
            EXPECT_LT(c0, 0.3);
            EXPECT_LT(worst, 0.3);
        }
    }
}

TEST(SynthScene, IntrinsicShotsAreAllDetectedAndCoverTheImage) {
    SceneSpec spec = smallScene(1352, 760);
    Renderer r(spec);
    for (Side side : {Side::Left, Side::Right}) {
        const std::vector<Pose> poses = intrinsicBoardPoses(spec, side);
        const std::vector<cv::Mat> shots = r.intrinsicShots(side);
        ASSERT_EQ(shots.size(), static_cast<size_t>(spec.calibration.intrinsicViews));
        cv::Rect2d reach(1e9, 1e9, 0, 0);
        double minX = 1e9, minY = 1e9, maxX = -1e9, maxY = -1e9;
        for (size_t k = 0; k < shots.size(); ++k) {
            double c0 = 1e9;
            const double worst = worstCornerErrorPx(shots[k], r.camera(side), poses[k], spec.board, &c0);
            ASSERT_GE(worst, 0) << "intrinsic view " << k << " of " << sideName(side) << " not detected";
            EXPECT_LT(c0, 0.3) << "view " << k;
            EXPECT_LT(worst, 0.5) << "view " << k;
            for (int j : {0, spec.board.innerCornersY - 1}) {
                for (int i : {0, spec.board.innerCornersX - 1}) {
                    const cv::Point2d p =
                        r.camera(side).project(poses[k].R * cv::Vec3d(i * 80.0, j * 80.0, 0) + poses[k].t);
                    minX = std::min(minX, p.x);
                    minY = std::min(minY, p.y);
                    maxX = std::max(maxX, p.x);
                    maxY = std::max(maxY, p.y);
                }
            }
        }
        EXPECT_LT(minX, 0.12 * 1352);
        EXPECT_LT(minY, 0.12 * 760);
        EXPECT_GT(maxX, 0.88 * 1352);
        EXPECT_GT(maxY, 0.88 * 760);
    }
}

}  // namespace
}  // namespace hotgauge::synth
