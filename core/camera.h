// Pinhole camera with OpenCV's radial/tangential distortion, placed in the world frame.
#pragma once

#include <opencv2/core.hpp>

namespace hotgauge {

// Intrinsics in OpenCV's convention: x right, y down, z forward (camera frame);
// distortion (k1, k2, p1, p2, k3) as in cv::calibrateCamera.
struct Intrinsics {
    double fxPx = 2000.0;
    double fyPx = 2000.0;
    double cxPx = 1351.5;
    double cyPx = 759.5;
    double k1 = 0.0, k2 = 0.0, p1 = 0.0, p2 = 0.0, k3 = 0.0;
    cv::Size imageSize{2704, 1520};

    [[nodiscard]] cv::Matx33d cameraMatrix() const;
    [[nodiscard]] cv::Mat distortionCoeffs() const;  // 1x5 CV_64F
    static Intrinsics fromOpenCv(const cv::Mat& K, const cv::Mat& dist, cv::Size size);
};

// Rigid pose world -> camera: X_cam = R * X_world + t (millimetres).
struct Pose {
    cv::Matx33d R = cv::Matx33d::eye();
    cv::Vec3d t{0, 0, 0};

    [[nodiscard]] cv::Vec3d centreWorld() const { return -(R.t() * t); }
    [[nodiscard]] cv::Vec3d toCamera(const cv::Vec3d& xWorld) const { return R * xWorld + t; }
    [[nodiscard]] cv::Vec3d toWorldDirection(const cv::Vec3d& dCam) const { return R.t() * dCam; }
    [[nodiscard]] Pose inverse() const { return Pose{R.t(), -(R.t() * t)}; }
    [[nodiscard]] Pose compose(const Pose& inner) const;  // this * inner (apply inner first)

    // A camera at centreWorld looking at targetWorld. The image's "up" (-y) is the
    // projection of upWorld; rollDeg then turns the camera about its optical axis.
    static Pose lookAt(const cv::Vec3d& centreWorld, const cv::Vec3d& targetWorld, const cv::Vec3d& upWorld,
                       double rollDeg);
};

struct CameraModel {
    Intrinsics intrinsics;
    Pose pose;  // world -> camera

    // Distort an ideal normalised point (x/z, y/z) and map it to pixels.
    [[nodiscard]] cv::Point2d normalisedToPixel(const cv::Point2d& xn) const;
    // Inverse of normalisedToPixel (iterative; accurate to < 1e-10 normalised units).
    [[nodiscard]] cv::Point2d pixelToNormalised(const cv::Point2d& px) const;
    // World point -> distorted pixel. Points behind the camera give NaN.
    [[nodiscard]] cv::Point2d project(const cv::Vec3d& xWorld) const;
    // Unit direction (world frame) of the ray through a pixel; origin is centreWorld().
    [[nodiscard]] cv::Vec3d rayWorld(const cv::Point2d& px) const;
    [[nodiscard]] cv::Vec3d centreWorld() const { return pose.centreWorld(); }
};

}  // namespace hotgauge
