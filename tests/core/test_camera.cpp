// Camera model: agreement with OpenCV's projectPoints/undistortPoints and exact round trips.
#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <random>

#include "core/camera.h"

namespace hotgauge {
namespace {

CameraModel makeCamera() {
    CameraModel cam;
    cam.intrinsics =
        Intrinsics{2010.0, 1995.0, 1360.2, 751.7, -0.06, 0.012, 0.0005, -0.0004, 0.001, {2704, 1520}};
    cam.pose = Pose::lookAt({-1250, 100, 5000}, {0, 0, 250}, {0, 1, 0}, 2.0);
    return cam;
}

TEST(Camera, ProjectionMatchesOpenCv) {
    const CameraModel cam = makeCamera();
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-1500, 1500);
    std::vector<cv::Point3d> pts;
    for (int i = 0; i < 200; ++i) pts.emplace_back(u(rng), u(rng), u(rng) * 0.2);
    cv::Mat rvec;
    cv::Rodrigues(cv::Mat(cam.pose.R), rvec);
    std::vector<cv::Point2d> ref;
    cv::projectPoints(pts, rvec, cv::Mat(cam.pose.t), cv::Mat(cam.intrinsics.cameraMatrix()),
                      cam.intrinsics.distortionCoeffs(), ref);
    for (size_t i = 0; i < pts.size(); ++i) {
        const cv::Point2d p = cam.project(cv::Vec3d(pts[i].x, pts[i].y, pts[i].z));
        EXPECT_NEAR(p.x, ref[i].x, 1e-8);
        EXPECT_NEAR(p.y, ref[i].y, 1e-8);
    }
}

TEST(Camera, RayThroughPixelProjectsBackToIt) {
    const CameraModel cam = makeCamera();
    for (double y = 0; y <= 1520; y += 95) {
        for (double x = 0; x <= 2704; x += 169) {
            const cv::Vec3d d = cam.rayWorld({x, y});
            const cv::Vec3d X = cam.centreWorld() + 4800.0 * d;
            const cv::Point2d p = cam.project(X);
            EXPECT_NEAR(p.x, x, 1e-7);
            EXPECT_NEAR(p.y, y, 1e-7);
        }
    }
}

TEST(Camera, LookAtPutsTargetOnOpticalAxisAndCentreWhereAsked) {
    const Pose p = Pose::lookAt({1250, -300, 4800}, {0, 0, 250}, {0, 1, 0}, 0.0);
    const cv::Vec3d c = p.centreWorld();
    EXPECT_NEAR(c[0], 1250, 1e-9);
    EXPECT_NEAR(c[1], -300, 1e-9);
    EXPECT_NEAR(c[2], 4800, 1e-9);
    const cv::Vec3d t = p.toCamera({0, 0, 250});
    EXPECT_NEAR(t[0], 0, 1e-9);
    EXPECT_NEAR(t[1], 0, 1e-9);
    EXPECT_GT(t[2], 0);
    // World +y is "up" in the image: a point further along +y projects to smaller image y.
    EXPECT_LT(p.toCamera({0, 100, 250})[1], 0);
    const cv::Matx33d should = p.R * p.R.t();
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) EXPECT_NEAR(should(i, j), i == j ? 1.0 : 0.0, 1e-12);
    EXPECT_NEAR(cv::determinant(p.R), 1.0, 1e-12);
}

}  // namespace
}  // namespace hotgauge
