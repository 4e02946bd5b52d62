// Helpers of the calibration tests: exact board projections and a simple drawn checkerboard.
#pragma once

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

#include "core/calibration.h"
#include "core/camera.h"
#include "core/scene_spec.h"

namespace hotgauge::calibtest {

// A board lying face up in a z-up world: the board's z (into the board) is world -z.
inline Pose boardLyingAt(double zMm, double yawDeg, cv::Vec3d centreMm, const BoardSpec& b) {
    const double a = yawDeg * CV_PI / 180.0, c = std::cos(a), s = std::sin(a);
    const cv::Matx33d R(c, s, 0, s, -c, 0, 0, 0, -1);  // columns: x, y, z of the board
    const cv::Vec3d half((b.innerCornersX - 1) * b.squareMm / 2, (b.innerCornersY - 1) * b.squareMm / 2, 0);
    const cv::Vec3d centre(centreMm[0], centreMm[1], zMm);
    return Pose{R, centre - R * half};
}

inline CameraModel stationCamera(bool right, cv::Size size = {2704, 1520}, double focalPx = 2000.0) {
    CameraModel cam;
    const double f = focalPx;
    cam.intrinsics = Intrinsics{f,
                                f * 1.0005,
                                size.width / 2.0 - 0.5 + 6.0,
                                size.height / 2.0 - 0.5 - 4.0,
                                -0.05,
                                0.01,
                                0.0004,
                                -0.0003,
                                0.0,
                                size};
    cam.pose = Pose::lookAt({right ? 1250.0 : -1250.0, 0, 5000}, {0, 0, 250}, {0, 1, 0}, right ? 180.0 : 0.0);
    return cam;
}

inline std::vector<cv::Point2f> projectBoard(const CameraModel& cam, const Pose& boardToWorld,
                                             const BoardSpec& b, double noisePx = 0.0, unsigned seed = 1) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> n(0.0, noisePx > 0 ? noisePx : 1.0);
    std::vector<cv::Point2f> px;
    for (const cv::Point3f& p : calib::boardObjectPoints(b)) {
        cv::Point2d q = cam.project(boardToWorld.toCamera(cv::Vec3d(p.x, p.y, p.z)));
        if (noisePx > 0) q += cv::Point2d(n(rng), n(rng));
        px.emplace_back(static_cast<float>(q.x), static_cast<float>(q.y));
    }
    return px;
}

// Hand-held intrinsics poses in the camera frame (world = camera): the board about distanceMm
// away, tilted up to ~35 deg, its centre spread over the image.
inline std::vector<Pose> handHeldPoses(const CameraModel& cam, const BoardSpec& b, int count,
                                       double distanceMm, unsigned seed = 3) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    std::vector<Pose> poses;
    const cv::Vec3d half((b.innerCornersX - 1) * b.squareMm / 2, (b.innerCornersY - 1) * b.squareMm / 2, 0);
    while (static_cast<int>(poses.size()) < count) {
        const cv::Vec3d rot(0.6 * u(rng), 0.6 * u(rng), 0.4 * u(rng));
        cv::Matx33d R;
        cv::Rodrigues(rot, R);
        const double z = distanceMm * (1.0 + 0.15 * u(rng));
        const double x = 0.45 * u(rng) * z * cam.intrinsics.imageSize.width / cam.intrinsics.fxPx;
        const double y = 0.4 * u(rng) * z * cam.intrinsics.imageSize.height / cam.intrinsics.fyPx;
        const Pose p{R, cv::Vec3d(x, y, z) - R * half};
        // Keep views whose board and margin are fully inside the image.
        bool inside = true;
        const double m = b.squareMm * 1.5;
        for (double bx : {-m, 2 * half[0] + m}) {
            for (double by : {-m, 2 * half[1] + m}) {
                const cv::Point2d q = cam.project(p.toCamera({bx, by, 0}));
                inside = inside && q.x > 5 && q.y > 5 && q.x < cam.intrinsics.imageSize.width - 5 &&
                         q.y < cam.intrinsics.imageSize.height - 5;
            }
        }
        if (inside) poses.push_back(p);
    }
    return poses;
}

// A simple rendering of the 10 x 7 board (black square at corner 0): polygons through the lens
// model filled at 4x resolution, area-averaged down, a little blur. Good to ~0.1 px.
inline cv::Mat drawBoard(const CameraModel& cam, const Pose& boardToWorld, const BoardSpec& b) {
    constexpr int kSuper = 4;
    constexpr int kShift = 4;
    const cv::Size size = cam.intrinsics.imageSize;
    cv::Mat big(size * kSuper, CV_8UC1, cv::Scalar(60));
    auto polygon = [&](double x0, double y0, double x1, double y1, int grey) {
        std::vector<cv::Point> poly;
        const int n = 8;
        const double xs[4] = {x0, x1, x1, x0}, ys[4] = {y0, y0, y1, y1};
        for (int e = 0; e < 4; ++e) {
            for (int k = 0; k < n; ++k) {
                const double t = static_cast<double>(k) / n;
                const double x = xs[e] + t * (xs[(e + 1) % 4] - xs[e]),
                             y = ys[e] + t * (ys[(e + 1) % 4] - ys[e]);
                const cv::Point2d q = cam.project(boardToWorld.toCamera({x, y, 0}));
                // Pixel centres: pixel x of the image is at kSuper * x + (kSuper - 1) / 2 here.
                const double bx = kSuper * q.x + (kSuper - 1) / 2.0, by = kSuper * q.y + (kSuper - 1) / 2.0;
                poly.emplace_back(static_cast<int>(std::lround(bx * (1 << kShift))),
                                  static_cast<int>(std::lround(by * (1 << kShift))));
            }
        }
        cv::fillPoly(big, std::vector<std::vector<cv::Point>>{poly}, cv::Scalar(grey), cv::LINE_8, kShift);
    };
    const double s = b.squareMm, m = b.marginMm;
    polygon(-s - m, -s - m, b.innerCornersX * s + m, b.innerCornersY * s + m, 225);
    for (int j = 0; j <= b.innerCornersY; ++j) {
        for (int i = 0; i <= b.innerCornersX; ++i) {
            if ((i + j) % 2 == 0) polygon((i - 1) * s, (j - 1) * s, i * s, j * s, 25);
        }
    }
    cv::Mat img;
    cv::resize(big, img, size, 0, 0, cv::INTER_AREA);
    cv::GaussianBlur(img, img, cv::Size(0, 0), 0.8);
    return img;
}

}  // namespace hotgauge::calibtest
