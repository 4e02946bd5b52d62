// Calibration math on exact correspondences and drawn boards: intrinsics, corner order, world frame.
#include <gtest/gtest.h>

#include <algorithm>

#include "core/calibration.h"
#include "tests/core/calibration_test_util.h"

namespace hotgauge {
namespace {

using calibtest::boardLyingAt;
using calibtest::drawBoard;
using calibtest::handHeldPoses;
using calibtest::projectBoard;
using calibtest::stationCamera;

double relErr(double got, double want) { return std::abs(got - want) / std::abs(want); }

TEST(CalibIntrinsics, RecoversTruthFromNoisyExactCorners) {
    const BoardSpec board;
    CameraModel cam = stationCamera(false);
    cam.pose = Pose{};
    const std::vector<Pose> poses = handHeldPoses(cam, board, 14, 2200.0);
    std::vector<calib::NamedCorners> views;
    for (size_t i = 0; i < poses.size(); ++i) {
        views.push_back({"view" + std::to_string(i),
                         projectBoard(cam, poses[i], board, 0.05, 10 + static_cast<unsigned>(i))});
    }
    const calib::IntrinsicsResult r = calib::calibrateIntrinsics(views, cam.intrinsics.imageSize, board);
    ASSERT_TRUE(r.ok) << r.error;
    EXPECT_TRUE(r.k3Fixed);
    EXPECT_EQ(r.used.size(), 14u);
    EXPECT_TRUE(r.rejected.empty());
    EXPECT_LT(r.rmsPx, 0.08);
    EXPECT_LT(relErr(r.intrinsics.fxPx, cam.intrinsics.fxPx), 0.001);
    EXPECT_LT(relErr(r.intrinsics.fyPx, cam.intrinsics.fyPx), 0.001);
    EXPECT_LT(relErr(r.intrinsics.cxPx, cam.intrinsics.cxPx), 0.002);
    EXPECT_LT(relErr(r.intrinsics.cyPx, cam.intrinsics.cyPx), 0.002);
    EXPECT_NEAR(r.intrinsics.k1, cam.intrinsics.k1, 0.003);
    EXPECT_NEAR(r.intrinsics.k2, cam.intrinsics.k2, 0.01);
    EXPECT_NEAR(r.intrinsics.p1, cam.intrinsics.p1, 1e-4);
    EXPECT_NEAR(r.intrinsics.p2, cam.intrinsics.p2, 1e-4);
}

TEST(CalibIntrinsics, DropsAnOutlierViewAndSaysWhy) {
    const BoardSpec board;
    CameraModel cam = stationCamera(false);
    cam.pose = Pose{};
    const std::vector<Pose> poses = handHeldPoses(cam, board, 10, 2200.0, 5);
    std::vector<calib::NamedCorners> views;
    for (size_t i = 0; i < poses.size(); ++i) {
        views.push_back({"view" + std::to_string(i),
                         projectBoard(cam, poses[i], board, 0.05, 30 + static_cast<unsigned>(i))});
    }
    views[3].cornersPx[20].x += 6.0f;  // a mis-detected corner spoils one view
    views[3].cornersPx[21].y -= 6.0f;
    const calib::IntrinsicsResult r = calib::calibrateIntrinsics(views, cam.intrinsics.imageSize, board);
    ASSERT_TRUE(r.ok) << r.error;
    ASSERT_EQ(r.rejected.size(), 1u);
    EXPECT_EQ(r.rejected[0].name, "view3");
    EXPECT_NE(r.rejected[0].reason.find("reprojection RMS"), std::string::npos);
    EXPECT_EQ(r.used.size(), 9u);
    EXPECT_LT(relErr(r.intrinsics.fxPx, cam.intrinsics.fxPx), 0.002);
}

TEST(CalibIntrinsics, TooFewViewsStatesTheMinimum) {
    const BoardSpec board;
    CameraModel cam = stationCamera(false);
    cam.pose = Pose{};
    const std::vector<Pose> poses = handHeldPoses(cam, board, 4, 2200.0);
    std::vector<calib::NamedCorners> views;
    for (size_t i = 0; i < poses.size(); ++i) {
        std::string name = "v";  // appended: `"v" + std::string` trips GCC 12's -Wrestrict (PR 105329)
        name += std::to_string(i);
        views.push_back({name, projectBoard(cam, poses[i], board)});
    }
    views.push_back({"short.png", {}});
    const calib::IntrinsicsResult r = calib::calibrateIntrinsics(views, cam.intrinsics.imageSize, board);
    EXPECT_FALSE(r.ok);
    EXPECT_NE(r.error.find("at least 5"), std::string::npos) << r.error;
    EXPECT_NE(r.error.find("short.png"), std::string::npos) << r.error;
}

// Every way OpenCV may hand the grid over (start corner, mirror) comes back in board order, in
// both cameras (the right one is rolled half round) and for a board turned any way on the table.
TEST(CalibOrder, AnyDetectedLabellingComesBackCanonical) {
    const BoardSpec board;
    const int nx = board.innerCornersX, ny = board.innerCornersY;
    for (bool right : {false, true}) {
        const CameraModel cam = stationCamera(right, {1352, 760}, 1000.0);
        for (double yaw : {0.0, 90.0, 180.0, 250.0}) {
            const Pose b2w = boardLyingAt(0.0, yaw, {0, 0, 0}, board);
            const std::vector<cv::Point2f> truth = projectBoard(cam, b2w, board);
            const cv::Mat img = drawBoard(cam, b2w, board);
            for (int fx = 0; fx < 2; ++fx) {
                for (int fy = 0; fy < 2; ++fy) {
                    std::vector<cv::Point2f> det(truth.size());
                    for (int y = 0; y < ny; ++y)
                        for (int x = 0; x < nx; ++x)
                            det[static_cast<size_t>(y * nx + x)] = truth[static_cast<size_t>(
                                (fy ? ny - 1 - y : y) * nx + (fx ? nx - 1 - x : x))];
                    const calib::OrderResult r = calib::orderCornersCanonically(det, board, img);
                    ASSERT_TRUE(r.ok) << r.error;
                    for (size_t i = 0; i < truth.size(); ++i) {
                        ASSERT_EQ(r.cornersPx[i], truth[i])
                            << "right=" << right << " yaw=" << yaw << " fx=" << fx << " fy=" << fy
                            << " corner " << i;
                    }
                }
            }
        }
    }
}

TEST(CalibOrder, SymmetricBoardIsRefused) {
    BoardSpec board;
    board.innerCornersX = 8;  // 9 x 7 squares: the same after a half turn
    const CameraModel cam = stationCamera(false, {1352, 760}, 1000.0);
    const Pose b2w = boardLyingAt(0.0, 0.0, {0, 0, 0}, board);
    const calib::OrderResult r =
        calib::orderCornersCanonically(projectBoard(cam, b2w, board), board, drawBoard(cam, b2w, board));
    EXPECT_FALSE(r.ok);
    EXPECT_NE(r.error.find("half round"), std::string::npos) << r.error;
}

TEST(CalibDetect, FindsDrawnBoardInOrderToSubpixel) {
    const BoardSpec board;
    for (bool right : {false, true}) {
        const CameraModel cam = stationCamera(right);
        const Pose b2w = boardLyingAt(500.0, 30.0, {100, -50, 0}, board);
        const std::vector<cv::Point2f> truth = projectBoard(cam, b2w, board);
        const calib::BoardDetection d = calib::detectBoard(drawBoard(cam, b2w, board), board);
        ASSERT_TRUE(d.found) << d.error;
        double worst = 0;
        cv::Point2d mean(0, 0);
        for (size_t i = 0; i < truth.size(); ++i) {
            worst = std::max(worst, static_cast<double>(cv::norm(d.cornersPx[i] - truth[i])));
            mean += cv::Point2d(d.cornersPx[i] - truth[i]) / static_cast<double>(truth.size());
        }
        EXPECT_LT(cv::norm(mean), 0.05);
        EXPECT_LT(worst, 0.15) << (right ? "right" : "left");
    }
}

TEST(CalibDetect, BlankImageIsNotABoard) {
    const calib::BoardDetection d =
        calib::detectBoard(cv::Mat(760, 1352, CV_8UC1, cv::Scalar(128)), BoardSpec{});
    EXPECT_FALSE(d.found);
    EXPECT_NE(d.error.find("not found"), std::string::npos) << d.error;
}

// The world frame and the station fit on exact corners: camera centres and the high board.
struct StationTruth {
    BoardSpec board;
    CameraModel cams[2] = {stationCamera(false), stationCamera(true)};
    Pose low = boardLyingAt(0.0, 20.0, {30, -40, 0}, board);
    Pose high = boardLyingAt(500.0, 24.0, {-20, 10, 0}, board);

    calib::StationInput input(double noisePx) const {
        calib::StationInput in;
        in.board = board;
        for (int s = 0; s < 2; ++s) {
            in.intrinsics[static_cast<size_t>(s)] = cams[s].intrinsics;
            in.low[static_cast<size_t>(s)] = {
                "low" + std::to_string(s),
                projectBoard(cams[s], low, board, noisePx, 100 + static_cast<unsigned>(s))};
            in.high[static_cast<size_t>(s)] = {
                "high" + std::to_string(s),
                projectBoard(cams[s], high, board, noisePx, 200 + static_cast<unsigned>(s))};
        }
        return in;
    }
    // Synthetic world -> calibrated world: through the low board's frame.
    cv::Vec3d toCalibrated(const cv::Vec3d& xSynth) const {
        return calib::lowBoardToWorld().toCamera(low.inverse().toCamera(xSynth));
    }
};

TEST(CalibStation, WorldFrameCentresAndHighBoardMatchTruth) {
    const StationTruth t;
    const calib::StationResult r = calib::calibrateStation(t.input(0.05));
    ASSERT_TRUE(r.ok) << r.error;
    const calib::StationCalibration& c = r.calibration;
    for (Side s : {Side::Left, Side::Right}) {
        const cv::Vec3d want = t.toCalibrated(t.cams[sideIndex(s)].centreWorld());
        const cv::Vec3d got = c.camera(s).centreWorldMm();
        EXPECT_LT(cv::norm(got - want), 3.0) << sideName(s) << " got " << got << " want " << want;
        EXPECT_NEAR(got[2], 5000.0, 3.0);  // the synthetic world is z up with the low board at 0
    }
    // The high board: 500 mm up, turned 4 deg on the table relative to the low one.
    EXPECT_NEAR(c.highBoardHeightMm, 500.0, 0.5);
    EXPECT_LT(c.highBoardTiltDeg, 0.05);
    for (const cv::Point3f& p : calib::boardObjectPoints(t.board)) {
        const cv::Vec3d X(p.x, p.y, p.z);
        const cv::Vec3d want = t.toCalibrated(t.high.toCamera(X));
        ASSERT_LT(cv::norm(c.highBoardToWorld.toCamera(X) - want), 1.5);
    }
    EXPECT_LT(c.stationRmsPx, 0.08);
    EXPECT_LT(c.highLeftRightMaxMm, 3.0);
    EXPECT_TRUE(c.warnings.empty());
    // The low board itself lies on z = 0 with its x along world x.
    EXPECT_NEAR(c.boardToWorld(false).toCamera({80, 0, 0})[0], 80.0, 1e-12);
    EXPECT_NEAR(c.boardToWorld(false).toCamera({80, 160, 0})[2], 0.0, 1e-12);
}

TEST(CalibStation, ExactCornersGiveExactGeometry) {
    const StationTruth t;
    const calib::StationResult r = calib::calibrateStation(t.input(0.0));
    ASSERT_TRUE(r.ok) << r.error;
    for (Side s : {Side::Left, Side::Right}) {
        const cv::Vec3d want = t.toCalibrated(t.cams[sideIndex(s)].centreWorld());
        EXPECT_LT(cv::norm(r.calibration.camera(s).centreWorldMm() - want), 0.05);
    }
    EXPECT_NEAR(r.calibration.highBoardHeightMm, 500.0, 0.01);
    EXPECT_LT(r.calibration.highLeftRightMaxMm, 0.05);
}

TEST(CalibStation, RefusesGivenHeightsThatDisagreeUnlessAccepted) {
    const StationTruth t;
    calib::StationInput in = t.input(0.02);
    in.givenLowHeightMm = 1000.0;
    in.givenHighHeightMm = 1500.0;
    calib::StationResult r = calib::calibrateStation(in);
    ASSERT_TRUE(r.ok) << r.error;
    EXPECT_TRUE(r.calibration.warnings.empty());
    EXPECT_DOUBLE_EQ(r.calibration.plantDatumMm(), 1000.0);
    in.givenHighHeightMm = 1510.0;
    r = calib::calibrateStation(in);
    EXPECT_FALSE(r.ok);
    EXPECT_TRUE(r.heightMismatch);
    EXPECT_NE(r.error.find("separation"), std::string::npos) << r.error;
    in.acceptHeightMismatch = true;
    r = calib::calibrateStation(in);
    ASSERT_TRUE(r.ok) << r.error;
    ASSERT_EQ(r.calibration.warnings.size(), 1u);
    EXPECT_NE(r.calibration.warnings[0].find("separation"), std::string::npos) << r.calibration.warnings[0];
}

TEST(CalibStation, WrongCornerCountNamesTheShot) {
    const StationTruth t;
    calib::StationInput in = t.input(0.0);
    in.high[1].cornersPx.pop_back();
    const calib::StationResult r = calib::calibrateStation(in);
    EXPECT_FALSE(r.ok);
    EXPECT_NE(r.error.find("high1"), std::string::npos) << r.error;
}

}  // namespace
}  // namespace hotgauge
