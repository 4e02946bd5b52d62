// Where a station can measure before it has measured: the 1-sigma of the diameter and of the axis
// height that the engine would report for a bar of a given size, height and direction through the
// measuring point, from the calibration alone (issue #18, "At commissioning"; docs/calibration.md).
#pragma once

#include <cmath>
#include <opencv2/core.hpp>

#include "core/calibration.h"
#include "core/measure/measure.h"

namespace hotgauge::measure {

// The nominal 1-sigma of one fitted edge along its profile (EdgePoint::positionSigmaPx) on the
// default synthetic station (SceneSpec{}: 2704 x 1520, a 190 mm bar at 5 m, blur 1 px, 8-bit, full
// well 10000 e-): 0.049 px, the root mean square over the engine's edge fits of its frames (0.048
// to 0.050 per frame, left and right alike; the median is 0.044 px, but the tangent planes add the
// rays' variances, so the RMS is the figure that reproduces the engine's sigma).
// tests/core/test_expected_sigma.cpp, NominalEdgeSigmaIsTheDefaultStationsRms, prints it.
inline constexpr double kNominalEdgeSigmaPx = 0.049;

// A bar through the measuring point, as the engine would see it.
struct ExpectedBar {
    double diameterMm = 190.0;
    double axisHeightMm = 250.0;  // world z: above the low board's surface
    // In the low board's frame (the world's x/y plane): 0 = world +x, 90 = world +y.
    double directionDeg = 90.0;
    double edgeSigmaPx = kNominalEdgeSigmaPx;  // each edge's position sigma along its profile
};

// One source of uncertainty, as the engine reports the total (Measurement::diameterSigmaMm,
// heightSigmaMm).
struct SigmaTerm {
    double diameterMm = std::nan("");
    double heightMm = std::nan("");
};

struct ExpectedSigma {
    // False when the engine could not measure the bar there at all: a camera inside the bar or
    // behind it, fewer than MeasureOptions::minProfilesPerCamera profiles in a camera, or a
    // cylinder fit that fails (the bar exactly along the baseline). The sigmas are NaN then.
    bool ok = false;
    // The total: the terms in quadrature, as the engine adds them.
    double diameterMm = std::nan("");
    double heightMm = std::nan("");
    SigmaTerm edges;  // the edge fits' noise through the tangent planes and the cylinder fit
    // The calibration's: its cameras' pose covariance (calib::stationPoseCovariance) through the
    // same planes (cameraPoseSigma), the same for every pair of this bar.
    SigmaTerm calibration;
    int profiles[2] = {0, 0};  // per camera (by sideIndex), within the measuring half length
};

// The spacing of the engine's profiles in `camera`'s image, in px: ProfileOptions::spacingPx, less
// where the engine's measuring window (measuringWindow) would hold fewer than its minProfiles of
// them (observeBar shrinks the spacing then, not below 2 px).
[[nodiscard]] double profileSpacingPx(const CameraModel& camera, const cv::Vec3d& measuringPointWorld,
                                      const MeasureOptions& options);

// The sigmas the engine would report for `bar` (the engine's own model, measure.cpp: each edge
// ray's angle variance from the edge's position sigma, each tangent plane fitted to the rays of
// its profiles along the measuring window, then pairSigma with the calibration's pose covariance),
// without noise of its own: the expected value of what a pair there reports.
// A bar of separately fitted edges: a thin one's edges, fitted whole, err together and the
// engine adds their cross covariance, which this leaves out. Reentrant.
[[nodiscard]] ExpectedSigma expectedSigma(const calib::StationCalibration& calibration,
                                          const MeasureOptions& options, const ExpectedBar& bar);

}  // namespace hotgauge::measure
