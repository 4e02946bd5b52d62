// The true diameter from silhouette tangent planes: each edge seen by a camera is a plane through
// its centre tangent to the cylinder; in a cross-section the circle tangent to all of them gives
// the diameter and the axis position directly (docs/physics.md, "Tangent planes").
#pragma once

#include <opencv2/core.hpp>
#include <span>
#include <vector>

namespace hotgauge::measure {

// A plane n . X = offset with unit normal n, oriented so that the bar's axis lies on the positive
// side (n . axisPoint - offset = +R).
struct TangentPlane {
    cv::Vec3d normal{0, 0, 1};
    double offsetMm = 0.0;
    double rmsRadians = 0.0;  // how far the rays it was fitted to stray from it
    int rays = 0;
    // How sure the plane is, as rotations about the camera centre it passes through: the normal
    // tilted to n + alpha tilt[0] + beta tilt[1] (tilt[0] the rays' mean direction, tilt[1] = n x
    // tilt[0], along the silhouette), and the covariance of (alpha, beta) in rad^2 from the rays'
    // scatter about the plane (zero for a plane that was not fitted).
    cv::Vec3d centre{0, 0, 0};
    cv::Vec3d tilt[2] = {{1, 0, 0}, {0, 1, 0}};
    cv::Matx22d tiltCovariance = cv::Matx22d::zeros();
};

// Fits the plane through `centre` that contains the given ray directions (unit or not), e.g. the
// back-projected points of one silhouette edge. `insideDirection` is any direction from the
// plane towards the bar (e.g. a ray through the bar's middle), used only to orient the normal.
// `rayVariances` (one per ray, rad^2, or empty): how far each ray's angle across the plane is
// uncertain, from the edge fits; the tilt covariance follows from them (the scatter of the rays
// about the plane when empty).
[[nodiscard]] TangentPlane fitTangentPlane(const cv::Vec3d& centre, std::span<const cv::Vec3d> rayDirections,
                                           const cv::Vec3d& insideDirection,
                                           std::span<const double> rayVariances = {});

struct CylinderFit {
    bool ok = false;
    cv::Vec3d axisDirection{0, 1, 0};
    cv::Vec3d axisPoint{0, 0, 0};  // the point of the axis nearest to `reference`
    double radiusMm = 0.0;
    double residualMm = 0.0;  // RMS of the tangency equations: how consistent the views are
    // Standard deviation of the radius for a 1 mm error in each plane offset: large when the
    // geometry cannot separate size from distance (baseline along the bar).
    double radiusSensitivity = 0.0;
    double heightSensitivity = 0.0;  // the same for the axis point's z
};

// The cylinder tangent to all planes (at least 3, from at least two distinct centres for a
// well-posed fit). The axis direction is the common direction of the planes (least squares);
// in the cross-section each plane is a line at distance R from the centre: a linear
// least-squares problem in (centre, R).
[[nodiscard]] CylinderFit fitCylinderToTangentPlanes(std::span<const TangentPlane> planes,
                                                     const cv::Vec3d& reference);

// 1-sigma uncertainties of a cylinder fitted to `planes` from their tilt covariances: of the
// radius, and of the height (z) of the axis where it passes `section` (the point of the axis
// nearest to it). The fit linearised by central differences in each plane's two tilts; the
// planes' errors independent but for the `cross` pairs. NaN when the perturbed fits fail.
struct CylinderSigma {
    double radiusMm = 0.0;
    double heightMm = 0.0;
};
// Planes whose errors are not independent (a thin bar's two edges, fitted together): the
// covariance of plane a's tilts with plane b's, Cov((alpha, beta)_a, (alpha, beta)_b).
struct TiltCrossCovariance {
    int a = 0, b = 1;
    cv::Matx22d covariance = cv::Matx22d::zeros();
};
[[nodiscard]] CylinderSigma cylinderSigma(std::span<const TangentPlane> planes, const cv::Vec3d& reference,
                                          const cv::Vec3d& section,
                                          std::span<const TiltCrossCovariance> cross = {});

// The same from the cameras' poses: plane i is seen by camera cameraOfPlane[i] (0 or 1); the
// covariance of both cameras' rotations about their centres (rad) and shifts of their centres
// (mm), 12 x 12 (calib::stationPoseCovariance). Moving a camera moves all its planes alike: the
// station's fixed error at this bar's place.
[[nodiscard]] CylinderSigma cameraPoseSigma(std::span<const TangentPlane> planes,
                                            std::span<const int> cameraOfPlane,
                                            const cv::Matx<double, 12, 12>& poseCovariance,
                                            const cv::Vec3d& reference, const cv::Vec3d& section);

// A pair's uncertainty, the one model the engine and expectedSigma use: its four planes (the left
// camera's two, then the right's) give what the edges leave uncertain (cylinderSigma, with `cross`)
// and what the cameras' poses do (cameraPoseSigma); independent, so their variances add to `total`.
// Reference and section: the measuring point.
struct PairSigma {
    CylinderSigma edges, calibration, total;
};
[[nodiscard]] PairSigma pairSigma(std::span<const TangentPlane, 4> planes,
                                  std::span<const TiltCrossCovariance> cross,
                                  const cv::Matx<double, 12, 12>& poseCovariance, const cv::Vec3d& point);

// The z of the fitted axis at its point nearest to `section`.
[[nodiscard]] double axisHeightAt(const CylinderFit& fit, const cv::Vec3d& section);

// The two tangent planes of a cylinder seen from a point (for tests and for the synthetic truth).
// Returns false when the point is inside the cylinder.
[[nodiscard]] bool tangentPlanesFrom(const cv::Vec3d& centre, const cv::Vec3d& axisPoint,
                                     const cv::Vec3d& axisDirection, double radiusMm, TangentPlane out[2]);

}  // namespace hotgauge::measure
