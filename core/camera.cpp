// Pinhole camera with OpenCV's distortion model: projection, inverse projection, placement.
#include "core/camera.h"

#include <cmath>
#include <limits>

namespace hotgauge {

cv::Matx33d Intrinsics::cameraMatrix() const { return {fxPx, 0, cxPx, 0, fyPx, cyPx, 0, 0, 1}; }

cv::Mat Intrinsics::distortionCoeffs() const { return (cv::Mat_<double>(1, 5) << k1, k2, p1, p2, k3); }

Intrinsics Intrinsics::fromOpenCv(const cv::Mat& K, const cv::Mat& dist, cv::Size size) {
    Intrinsics in;
    in.fxPx = K.at<double>(0, 0);
    in.fyPx = K.at<double>(1, 1);
    in.cxPx = K.at<double>(0, 2);
    in.cyPx = K.at<double>(1, 2);
    const cv::Mat d = dist.reshape(1, 1);
    auto coeff = [&](int i) { return i < d.cols ? d.at<double>(0, i) : 0.0; };
    in.k1 = coeff(0);
    in.k2 = coeff(1);
    in.p1 = coeff(2);
    in.p2 = coeff(3);
    in.k3 = coeff(4);
    in.imageSize = size;
    return in;
}

Pose Pose::compose(const Pose& inner) const { return Pose{R * inner.R, R * inner.t + t}; }

Pose Pose::lookAt(const cv::Vec3d& centreWorld, const cv::Vec3d& targetWorld, const cv::Vec3d& upWorld,
                  double rollDeg) {
    const cv::Vec3d z = cv::normalize(targetWorld - centreWorld);
    // Image y points down, so the camera's y axis is "minus up" made orthogonal to z.
    cv::Vec3d y = -(upWorld - upWorld.dot(z) * z);
    if (cv::norm(y) < 1e-9) {  // looking along "up": any perpendicular will do
        y = std::abs(z[0]) < 0.9 ? cv::Vec3d(1, 0, 0).cross(z) : cv::Vec3d(0, 1, 0).cross(z);
    }
    y = cv::normalize(y);
    cv::Vec3d x = y.cross(z);
    const double a = rollDeg * CV_PI / 180.0;
    const cv::Vec3d xr = std::cos(a) * x + std::sin(a) * y;
    const cv::Vec3d yr = -std::sin(a) * x + std::cos(a) * y;
    // Rows of R are the camera axes expressed in world coordinates.
    cv::Matx33d R(xr[0], xr[1], xr[2], yr[0], yr[1], yr[2], z[0], z[1], z[2]);
    return Pose{R, -(R * centreWorld)};
}

cv::Point2d CameraModel::normalisedToPixel(const cv::Point2d& xn) const {
    const Intrinsics& in = intrinsics;
    const double x = xn.x, y = xn.y;
    const double r2 = x * x + y * y;
    const double radial = 1.0 + r2 * (in.k1 + r2 * (in.k2 + r2 * in.k3));
    const double xd = x * radial + 2.0 * in.p1 * x * y + in.p2 * (r2 + 2.0 * x * x);
    const double yd = y * radial + in.p1 * (r2 + 2.0 * y * y) + 2.0 * in.p2 * x * y;
    return {in.fxPx * xd + in.cxPx, in.fyPx * yd + in.cyPx};
}

cv::Point2d CameraModel::pixelToNormalised(const cv::Point2d& px) const {
    const Intrinsics& in = intrinsics;
    const double xd = (px.x - in.cxPx) / in.fxPx;
    const double yd = (px.y - in.cyPx) / in.fyPx;
    // Newton's method on the forward model; converges in a handful of steps for
    // any lens a measuring station would use (|distortion| well below 50 %).
    double x = xd, y = yd;
    for (int it = 0; it < 20; ++it) {
        const double r2 = x * x + y * y;
        const double radial = 1.0 + r2 * (in.k1 + r2 * (in.k2 + r2 * in.k3));
        const double dRadial = in.k1 + r2 * (2.0 * in.k2 + 3.0 * r2 * in.k3);  // d radial / d r2
        const double fx = x * radial + 2.0 * in.p1 * x * y + in.p2 * (r2 + 2.0 * x * x) - xd;
        const double fy = y * radial + in.p1 * (r2 + 2.0 * y * y) + 2.0 * in.p2 * x * y - yd;
        const double j11 = radial + 2.0 * x * x * dRadial + 2.0 * in.p1 * y + 6.0 * in.p2 * x;
        const double j12 = 2.0 * x * y * dRadial + 2.0 * in.p1 * x + 2.0 * in.p2 * y;
        const double j21 = 2.0 * x * y * dRadial + 2.0 * in.p1 * x + 2.0 * in.p2 * y;
        const double j22 = radial + 2.0 * y * y * dRadial + 6.0 * in.p1 * y + 2.0 * in.p2 * x;
        const double det = j11 * j22 - j12 * j21;
        const double dx = (j22 * fx - j12 * fy) / det;
        const double dy = (-j21 * fx + j11 * fy) / det;
        x -= dx;
        y -= dy;
        if (dx * dx + dy * dy < 1e-26) break;
    }
    return {x, y};
}

cv::Point2d CameraModel::project(const cv::Vec3d& xWorld) const {
    const cv::Vec3d c = pose.toCamera(xWorld);
    if (c[2] <= 0.0) {
        const double nan = std::numeric_limits<double>::quiet_NaN();
        return {nan, nan};
    }
    return normalisedToPixel({c[0] / c[2], c[1] / c[2]});
}

cv::Vec3d CameraModel::rayWorld(const cv::Point2d& px) const {
    const cv::Point2d n = pixelToNormalised(px);
    return cv::normalize(pose.toWorldDirection(cv::Vec3d(n.x, n.y, 1.0)));
}

}  // namespace hotgauge
