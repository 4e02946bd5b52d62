// Expected diameter and height sigma of a bar through the measuring point, from the calibration.
#include "core/measure/expected_sigma.h"

#include <algorithm>
#include <array>
#include <vector>

#include "core/measure/tangent_geometry.h"

namespace hotgauge::measure {

namespace {

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

// Camera k's two tangent planes of the bar, each fitted to the rays through its silhouette points
// at `count` profiles evenly along the measuring window, each ray with the variance of its angle
// across the plane that an edge of position sigma `edgeSigmaPx` gives it (as raysOf does: the
// sigma times how far the ray turns for a pixel's step across the bar there). False when the
// camera does not see the bar.
bool fittedPlanes(const CameraModel& cam, const cv::Vec3d& axisPoint, const cv::Vec3d& axis, double radiusMm,
                  double halfLengthMm, int count, double edgeSigmaPx, TangentPlane out[2]) {
    const cv::Vec3d centre = cam.centreWorld();
    TangentPlane exact[2];
    if (!tangentPlanesFrom(centre, axisPoint, axis, radiusMm, exact)) return false;
    std::vector<cv::Vec3d> rays;
    std::vector<double> variances;
    for (int side = 0; side < 2; ++side) {
        rays.clear();
        variances.clear();
        cv::Vec3d inside(0, 0, 0);
        for (int i = 0; i < count; ++i) {
            const double s = count > 1 ? halfLengthMm * (2.0 * i / (count - 1) - 1.0) : 0.0;
            const cv::Vec3d onAxis = axisPoint + s * axis;
            // The plane's normal points from the silhouette towards the axis.
            const cv::Vec3d onEdge = onAxis - radiusMm * exact[side].normal;
            const cv::Point2d px = cam.project(onEdge), ahead = cam.project(onEdge + axis);
            if (!std::isfinite(px.x) || !std::isfinite(ahead.x)) return false;
            const cv::Point2d along = ahead - px;
            const double len = std::hypot(along.x, along.y);
            if (!(len > 0)) return false;
            const cv::Point2d across(-along.y / len, along.x / len);
            const cv::Vec3d ray = cv::normalize(cam.rayWorld(px));
            const double sigmaRad = edgeSigmaPx * cv::norm(rayTurnPerPx(cam, px, ray, across));
            rays.push_back(ray);
            variances.push_back(sigmaRad * sigmaRad);
            inside += onAxis - centre;
        }
        out[side] = fitTangentPlane(centre, rays, inside, variances);
    }
    return true;
}

// The engine's profiles of camera k within the measuring half length: the bar's image length
// over that stretch at the engine's spacing.
int profileCount(const CameraModel& cam, const cv::Vec3d& axisPoint, const cv::Vec3d& axis,
                 double halfLengthMm, double spacingPx) {
    const cv::Point2d a = cam.project(axisPoint - halfLengthMm * axis);
    const cv::Point2d b = cam.project(axisPoint + halfLengthMm * axis);
    const double lengthPx = cv::norm(b - a);
    if (!std::isfinite(lengthPx) || !(spacingPx > 0)) return 0;
    return static_cast<int>(lengthPx / spacingPx) + 1;
}

}  // namespace

double profileSpacingPx(const CameraModel& cam, const cv::Vec3d& point, const MeasureOptions& options) {
    const ProfileWindow w = measuringWindow(cam, point, options);
    const double spacing = options.profiles.spacingPx;
    if (!(w.halfLengthPx > 0)) return spacing;
    return std::max(2.0, std::min(spacing, 2.0 * w.halfLengthPx / (w.minProfiles - 1)));
}

ExpectedSigma expectedSigma(const calib::StationCalibration& cal, const MeasureOptions& options,
                            const ExpectedBar& bar) {
    ExpectedSigma out;
    const cv::Vec3d point = measuringPoint(cal);
    const cv::Vec3d axisPoint(point[0], point[1], bar.axisHeightMm);
    const double rad = bar.directionDeg * kDegToRad;
    const cv::Vec3d axis(std::cos(rad), std::sin(rad), 0.0);
    const double radiusMm = 0.5 * bar.diameterMm;
    std::array<TangentPlane, 4> planes;  // both cameras, both edges (the engine's order)
    for (Side s : {Side::Left, Side::Right}) {
        const int k = sideIndex(s);
        const CameraModel cam = cal.cameraModel(s);
        const int count = profileCount(cam, axisPoint, axis, options.measureHalfLengthMm,
                                       profileSpacingPx(cam, point, options));
        out.profiles[k] = count;
        if (count < std::max(3, options.minProfilesPerCamera)) return out;
        if (!fittedPlanes(cam, axisPoint, axis, radiusMm, options.measureHalfLengthMm, count, bar.edgeSigmaPx,
                          &planes[static_cast<size_t>(2 * k)]))
            return out;
    }
    // The engine's model at the engine's measuring point (no thin-bar cross terms: see the header).
    const PairSigma sigma = pairSigma(planes, {}, calib::stationPoseCovariance(cal), point);
    for (const CylinderSigma& c : {sigma.edges, sigma.calibration})
        if (!std::isfinite(c.radiusMm) || !std::isfinite(c.heightMm)) return out;
    out.edges = {2.0 * sigma.edges.radiusMm, sigma.edges.heightMm};
    out.calibration = {2.0 * sigma.calibration.radiusMm, sigma.calibration.heightMm};
    out.diameterMm = 2.0 * sigma.total.radiusMm;
    out.heightMm = sigma.total.heightMm;
    out.ok = true;
    return out;
}

}  // namespace hotgauge::measure
