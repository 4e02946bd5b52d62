// Checkerboard calibration of the two-camera station: corner detection in a canonical order,
// per-camera intrinsics, board poses, and the calibrated world frame built on the low board.
#pragma once

#include <array>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/scene_spec.h"
#include "core/side.h"

namespace hotgauge::calib {

// ---- Board geometry ------------------------------------------------------------------------
// Board frame (same contract as core/synth/scene.h): origin at inner corner 0, the inner corner
// of the black outer corner square; x along the rows of innerCornersX corners, y along the
// columns, z = x cross y into the board (away from the viewer). Corner index = y * nx + x.
[[nodiscard]] std::vector<cv::Point3f> boardObjectPoints(const BoardSpec& board);
[[nodiscard]] int boardCornerCount(const BoardSpec& board);

// ---- Detection -----------------------------------------------------------------------------
struct BoardDetection {
    bool found = false;
    std::vector<cv::Point2f> cornersPx;  // subpixel, canonical board order (see above)
    std::string error;                   // why not found ("" when found)
};

// Finds the board in an 8/16-bit grey or colour image, refines the corners to subpixel and puts
// them in the canonical order. Reentrant; no I/O.
[[nodiscard]] BoardDetection detectBoard(const cv::Mat& image, const BoardSpec& board);

// The size the board was probably meant to have when `board` is not found in `image`: one
// inner corner fewer each way, the squares counted instead of the inner corners (10 x 7 given
// for a 9 x 6 board). A quick look (reduced scale, OpenCV's fast check; then the full-resolution
// detector without its exhaustive search), cheap next to the search that failed; nullopt when
// that size is not there either. Reentrant; no I/O.
[[nodiscard]] std::optional<BoardSpec> suggestBoardSize(const cv::Mat& image, const BoardSpec& board);

// Puts a detected grid (OpenCV's order: rows of corners, any of the start corners or
// mirrorings) into the canonical board order. The start corner is found from the colour of the
// outer corner squares sampled in `grey` (8-bit); the mirror from the handedness in the image.
// Fails when the board's pattern is symmetric (both counts of squares odd or both even) or the
// squares cannot be told apart in the image.
struct OrderResult {
    bool ok = false;
    std::vector<cv::Point2f> cornersPx;
    std::string error;
};
[[nodiscard]] OrderResult orderCornersCanonically(const std::vector<cv::Point2f>& detected,
                                                  const BoardSpec& board, const cv::Mat& grey);

// ---- Intrinsics ----------------------------------------------------------------------------
struct NamedCorners {
    std::string name;                    // the image it came from (for messages)
    std::vector<cv::Point2f> cornersPx;  // canonical order
};

struct RejectedView {
    std::string name;
    std::string reason;
};

struct IntrinsicsOptions {
    int minViews = 5;            // fewer usable views than this is an error
    int fitK3MinViews = 15;      // below this many views k3 is fixed at 0 (it overfits)
    double outlierFactor = 3.0;  // a view whose RMS exceeds max(factor * median, floor) is dropped
    double outlierFloorPx = 0.5;
};

struct IntrinsicsResult {
    bool ok = false;
    std::string error;
    Intrinsics intrinsics;
    double rmsPx = 0.0;
    bool k3Fixed = true;
    std::vector<std::string> used;
    std::vector<double> usedRmsPx;  // per used view
    std::vector<RejectedView> rejected;
};

// cv::calibrateCamera on the views, with one round of outlier-view rejection.
[[nodiscard]] IntrinsicsResult calibrateIntrinsics(const std::vector<NamedCorners>& views, cv::Size imageSize,
                                                   const BoardSpec& board,
                                                   const IntrinsicsOptions& options = {});

// ---- Board poses ---------------------------------------------------------------------------
struct BoardPose {
    Pose boardToCamera;
    double rmsPx = 0.0;
};
[[nodiscard]] BoardPose estimateBoardPose(const std::vector<cv::Point2f>& cornersPx,
                                          const Intrinsics& intrinsics, const BoardSpec& board);

// Distorted pixels -> ideal pinhole pixels with the same camera matrix.
[[nodiscard]] std::vector<cv::Point2d> undistortPixels(const std::vector<cv::Point2f>& cornersPx,
                                                       const Intrinsics& intrinsics);

// ---- Station and calibrated world frame ------------------------------------------------------
// Calibrated world frame: origin at corner 0 of the low board, x along the board's x, z up
// (from the board surface towards the cameras), so the low board surface is z = 0. Because the
// board's z points into the board, board -> world is a half turn about x: (x, -y, -z).
[[nodiscard]] Pose lowBoardToWorld();

struct StationInput {
    BoardSpec board;
    std::array<Intrinsics, 2> intrinsics;  // by sideIndex
    std::array<NamedCorners, 2> low;       // low board shot of each camera
    std::array<NamedCorners, 2> high;
    std::optional<double> givenLowHeightMm;  // plant heights of the two board surfaces (datum)
    std::optional<double> givenHighHeightMm;
    double separationToleranceMm = 3.0;  // measured vs given low->high separation
    // Plant height of the cameras' optical centres as measured on site (tape, drawing): a second
    // check of the scale, since a wrong square size scales every distance the fit finds.
    std::optional<double> givenCameraHeightMm;
    double cameraHeightToleranceMm = 50.0;
    // A disagreement with the given heights is an error (a wrong --square-mm calibrates otherwise
    // "fine" and measures every bar at the wrong scale); accepted, it is a warning in the file.
    bool acceptHeightMismatch = false;
};

struct CameraBoardView {
    std::string image;
    std::vector<cv::Point2d> cornersPx;             // as detected (distorted)
    std::vector<cv::Point2d> cornersUndistortedPx;  // ideal pinhole, same camera matrix
    Pose boardToCamera;                             // from the final station fit
    double rmsPx = 0.0;                             // reprojection RMS of this view in that fit
};

struct CameraCalibration {
    Intrinsics intrinsics;
    std::string intrinsicsSource;  // "shots" or "config"
    double intrinsicsRmsPx = 0.0;  // calibrateCamera RMS (0 when from config)
    bool k3Fixed = true;
    std::vector<std::string> viewsUsed;
    std::vector<RejectedView> viewsRejected;
    Pose worldToCamera;  // calibrated world -> camera
    CameraBoardView low, high;

    [[nodiscard]] CameraModel model() const { return CameraModel{intrinsics, worldToCamera}; }
    [[nodiscard]] cv::Vec3d centreWorldMm() const { return worldToCamera.centreWorld(); }
};

struct StationCalibration {
    BoardSpec board;
    std::array<CameraCalibration, 2> cameras;  // by sideIndex
    Pose highBoardToWorld;
    double highBoardHeightMm = 0.0;  // z of the high board's centre in the world frame
    double highBoardTiltDeg = 0.0;   // angle between the high and low board normals
    // The high board located by each camera alone (through its low-board pose): how far apart
    // the two estimates put its corners (max) and its centre height (difference, right - left).
    double highLeftRightMaxMm = 0.0;
    double highLeftRightHeightMm = 0.0;
    double stationRmsPx = 0.0;  // joint fit of both cameras and the high board, all four shots
    std::optional<double> givenLowHeightMm;
    std::optional<double> givenHighHeightMm;
    std::vector<std::string> warnings;
    std::string createdUtc;  // filled by the tool that writes the file
    std::string toolVersion;

    [[nodiscard]] const CameraCalibration& camera(Side s) const { return cameras[sideIndex(s)]; }
    [[nodiscard]] CameraModel cameraModel(Side s) const { return camera(s).model(); }
    [[nodiscard]] Pose boardToWorld(bool high) const { return high ? highBoardToWorld : lowBoardToWorld(); }
    // Plant height of world z = 0 (the given low height), 0 when not given.
    [[nodiscard]] double plantDatumMm() const { return givenLowHeightMm.value_or(0.0); }
};

// How well the calibration fixes the cameras in the world: the covariance (12 x 12) of each
// camera's rotation about its centre (rad, world axes) and shift of its centre (mm), left camera's
// six then the right's. From the joint station fit (both cameras, the high board's pose; the low
// board is the world) at its solution: its Jacobian over all four views' corners and their scatter.
// The two cameras' errors are correlated through the high board they share. Zero when the
// calibration holds no corners to say it.
using StationPoseCovariance = cv::Matx<double, 12, 12>;
[[nodiscard]] StationPoseCovariance stationPoseCovariance(const StationCalibration& calibration);

// The camera moved by a rotation about its centre (world axes, rad) and a shift of its centre (mm).
[[nodiscard]] Pose perturbedPose(const Pose& worldToCamera, const cv::Vec3d& rotation,
                                 const cv::Vec3d& shift);

struct StationResult {
    bool ok = false;
    bool heightMismatch = false;  // failed only because the given heights disagree (see StationInput)
    std::string error;
    StationCalibration calibration;
};

// Board poses from each camera, the world frame on the low board, a joint refinement of both
// camera poses and the high board's pose over all four shots, the left/right agreement on the
// high board and the cross-check against the given heights (an error when off by more than the
// tolerance, unless accepted: then a warning). Intrinsics bookkeeping (source, views) is left for the caller
// to fill.
[[nodiscard]] StationResult calibrateStation(const StationInput& input);

}  // namespace hotgauge::calib
