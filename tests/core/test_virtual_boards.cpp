// Virtual boards: exact pose interpolation reproduces projected truth; the paper's image-space
// interpolation is off by a measurable amount; cached boards interpolate continuously.
#include <gtest/gtest.h>

#include "core/measure/virtual_boards.h"
#include "tests/core/calibration_test_util.h"

namespace hotgauge::measure {
namespace {

using calibtest::boardLyingAt;
using calibtest::projectBoard;
using calibtest::stationCamera;

struct BoardsStation {
    BoardSpec board;
    CameraModel cams[2] = {stationCamera(false), stationCamera(true)};
    Pose low = boardLyingAt(0.0, 10.0, {30, -40, 0}, board);
    Pose high = boardLyingAt(500.0, 10.0, {-20, 10, 0}, board);
    calib::StationCalibration cal;

    BoardsStation() {
        calib::StationInput in;
        in.board = board;
        for (int s = 0; s < 2; ++s) {
            in.intrinsics[static_cast<size_t>(s)] = cams[s].intrinsics;
            in.low[static_cast<size_t>(s)] = {"low", projectBoard(cams[s], low, board)};
            in.high[static_cast<size_t>(s)] = {"high", projectBoard(cams[s], high, board)};
        }
        const calib::StationResult r = calib::calibrateStation(in);
        EXPECT_TRUE(r.ok) << r.error;
        cal = r.calibration;
    }

    // Ideal-pinhole projection of the true board at lambda.
    std::vector<cv::Point2d> truthAt(double lambda, int side) const {
        const Pose p = interpolateBoardPose(low, high, lambda);
        std::vector<cv::Point2d> out;
        for (const cv::Point3f& q : calib::boardObjectPoints(board)) {
            const cv::Vec3d c = cams[side].pose.toCamera(p.toCamera(cv::Vec3d(q.x, q.y, q.z)));
            const Intrinsics& in = cams[side].intrinsics;
            out.emplace_back(in.fxPx * c[0] / c[2] + in.cxPx, in.fyPx * c[1] / c[2] + in.cyPx);
        }
        return out;
    }
};

double maxDistance(const std::vector<cv::Point2d>& a, const std::vector<cv::Point2d>& b) {
    double m = 0;
    for (size_t i = 0; i < a.size(); ++i) m = std::max(m, cv::norm(a[i] - b[i]));
    return m;
}

cv::Point2d apply(const cv::Matx33d& H, const cv::Point2d& p) {
    const cv::Vec3d v = H * cv::Vec3d(p.x, p.y, 1);
    return {v[0] / v[2], v[1] / v[2]};
}

TEST(VirtualBoards, ExactModeReproducesTheProjectedTruthAtEveryHeight) {
    const BoardsStation st;
    for (double lambda : {0.0, 0.25, 0.5, 0.8, 1.0}) {
        const VirtualBoard vb = makeVirtualBoard(st.cal, lambda, BoardInterpolation::Exact);
        for (int s = 0; s < 2; ++s)
            EXPECT_LT(maxDistance(vb.cornersPx[s], st.truthAt(lambda, s)), 1e-3) << lambda;
        EXPECT_NEAR(vb.heightMm, 500.0 * lambda, 0.05);
    }
}

TEST(VirtualBoards, ImageSpaceInterpolationIsExactAtTheEndsAndOffBetween) {
    const BoardsStation st;
    double worstMid = 0;
    for (double lambda : {0.0, 0.5, 1.0}) {
        const VirtualBoard vb = makeVirtualBoard(st.cal, lambda, BoardInterpolation::Image);
        const double err = std::max(maxDistance(vb.cornersPx[0], st.truthAt(lambda, 0)),
                                    maxDistance(vb.cornersPx[1], st.truthAt(lambda, 1)));
        if (lambda == 0.5)
            worstMid = err;
        else
            EXPECT_LT(err, 1e-3) << lambda;
    }
    // Perspective does not keep midpoints (docs/physics.md, "Perspective and midpoints"): at 5 m
    // with boards 500 mm apart the paper's virtual board is off by a few tenths of a pixel halfway.
    EXPECT_GT(worstMid, 0.1);
    EXPECT_LT(worstMid, 3.0);
}

TEST(VirtualBoards, HomographiesMapCornersBetweenImagesAndToMillimetres) {
    const BoardsStation st;
    const VirtualBoard vb = makeVirtualBoard(st.cal, 0.4, BoardInterpolation::Exact);
    const std::vector<cv::Point3f> obj = calib::boardObjectPoints(st.board);
    for (size_t i = 0; i < obj.size(); ++i) {
        EXPECT_LT(cv::norm(apply(vb.rightToLeft, vb.cornersPx[1][i]) - vb.cornersPx[0][i]),
                  1e-4);  // findHomography works near float precision
        EXPECT_LT(cv::norm(apply(vb.leftToBoardMm, vb.cornersPx[0][i]) - cv::Point2d(obj[i].x, obj[i].y)),
                  2e-4);
    }
}

TEST(VirtualBoards, CachedBoardsInterpolateWithoutReEstimation) {
    const BoardsStation st;
    const VirtualBoardSet set(st.cal, 41, -0.2, 1.2, BoardInterpolation::Exact);
    ASSERT_EQ(set.size(), 41);
    for (double lambda : {0.013, 0.5123, 0.97}) {
        const VirtualBoard direct = makeVirtualBoard(st.cal, lambda, BoardInterpolation::Exact);
        const VirtualBoard cached = set.interpolate(lambda);
        EXPECT_LT(maxDistance(cached.cornersPx[0], direct.cornersPx[0]), 0.01);
        // The blended homography registers the right corners onto the left ones.
        double worst = 0;
        for (size_t i = 0; i < direct.cornersPx[1].size(); ++i)
            worst = std::max(
                worst, cv::norm(apply(cached.rightToLeft, direct.cornersPx[1][i]) - direct.cornersPx[0][i]));
        EXPECT_LT(worst, 0.01) << lambda;
        EXPECT_NEAR(cached.heightMm, direct.heightMm, 0.01);
    }
}

}  // namespace
}  // namespace hotgauge::measure
