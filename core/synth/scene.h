// Ground truth of the synthetic station and the calibration shots it renders.
// (Contract between the renderer and its users; implemented in core/synth/.)
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "core/camera.h"
#include "core/scene_spec.h"
#include "core/side.h"

namespace hotgauge::synth {

// Gives both cameras another image size with the same field of view: focal length and
// principal-point offsets scale with the width.
void resizeCameras(SceneSpec& spec, int widthPx, int heightPx);

// The true camera of one side (intrinsics and pose in the synthetic world frame).
// Pose::lookAt with up = world +y (lookAt itself copes with a camera looking along y);
// fx = fy = focalPx, principal point at the image centre ((w-1)/2, (h-1)/2) plus the offsets.
[[nodiscard]] CameraModel trueCamera(const SceneSpec& spec, Side side);

// Board frame (the contract for calibration too): origin at inner corner 0, which is the inner
// corner of the outer corner square that is black; x along the rows (innerCornersX corners,
// spacing squareMm), y along the columns (innerCornersY corners); z = x cross y points into the
// board, away from the side it is seen from (OpenCV's object-point convention).
// Returned as a Pose mapping board coordinates to synthetic world coordinates.
// Square (i, j) (i = 0..innerCornersX, j = 0..innerCornersY) covers board x in
// [(i-1) s, i s], y in [(j-1) s, j s] and is black when i + j is even.
[[nodiscard]] Pose trueBoardToWorld(const SceneSpec& spec, bool high);

// The hand-held board poses (board -> world) of the intrinsics shots of one camera.
// Each board (with its margin) lies wholly inside the image, tilted at most ~40 degrees,
// and the set reaches into every corner of the image.
[[nodiscard]] std::vector<Pose> intrinsicBoardPoses(const SceneSpec& spec, Side side);

// Rendered calibration shots (same sensor model as the recording).
[[nodiscard]] std::vector<cv::Mat> renderIntrinsicShots(const SceneSpec& spec, Side side);
[[nodiscard]] cv::Mat renderBoardShot(const SceneSpec& spec, bool high, Side side);

// ---------------------------------------------------------------- the bar at one instant

// headStartMm at or above this means an endless bar: no head, no tail.
inline constexpr double kEndlessHeadMm = 1.0e8;

// Axial coordinate s: millimetres along `direction` from the foot of the spec's axis point
// (bar.axisXMm, bar.axisYMm) — jitter moves the axis across, never along, so s is stable.
struct BarState {
    bool present = false;            // false during a bar gap (absentFraction)
    cv::Vec3d axisPointMm{0, 0, 0};  // axis point at s = 0 (with this instant's jitter)
    cv::Vec3d direction{0, 1, 0};    // unit, horizontal: (sin yaw, cos yaw, 0)
    double diameterMm = 0.0;         // at s = 0 at this instant (taper moves with the bar)
    double taperMmPerM = 0.0;        // dD/ds
    double headMm = 0.0;             // s of the head's end face (+inf for an endless bar)
    double tailMm = 0.0;             // s of the tail's end face (-inf for an endless bar)
    double travelMm = 0.0;           // axial displacement since t = 0 (moves the texture)

    [[nodiscard]] double diameterAt(double sMm) const { return diameterMm + taperMmPerM * 1e-3 * sMm; }
    [[nodiscard]] double axialOf(const cv::Vec3d& pMm) const { return (pMm - axisPointMm).dot(direction); }
    [[nodiscard]] cv::Vec3d pointAt(double sMm) const { return axisPointMm + sMm * direction; }
};

// The bar at scene time timeS (seconds since the first left exposure): head at
// headStartMm + speed t, smooth lateral/height jitter from the seed, gaps in slots of
// kGapSlotFrames frame periods (a slot is absent with probability absentFraction).
inline constexpr int kGapSlotFrames = 8;
[[nodiscard]] BarState barStateAt(const SceneSpec& spec, double timeS);

// The measuring cross-section: the foot of the perpendicular from the station centre
// (calibration.boardCentreX/YMm, plan view) onto the axis.
[[nodiscard]] double stationAxialMm(const SceneSpec& spec, const BarState& bar);

// Truth at one instant as seen by one camera (the left one for truth.csv).
struct Truth {
    double diameterMm = 0.0;         // at the measuring cross-section (taper included)
    cv::Vec3d axisPointMm{0, 0, 0};  // on the axis at the measuring cross-section
    bool present = false;            // bar there and its cross-section inside the image
};
[[nodiscard]] Truth truthAt(const SceneSpec& spec, double timeS, const CameraModel& camera);

// ---------------------------------------------------------------- steam and scale clouds

// A semi-transparent sphere; opacity along a ray is opacity * chord / diameter.
struct SteamBlob {
    cv::Vec3d centreMm{0, 0, 0};
    double radiusMm = 0.0;
};
// The clouds at timeS (steam.blobsPerFrame of them, each drifting for a short life near the
// bar at the station, then reborn elsewhere); the same for both cameras at the same instant.
[[nodiscard]] std::vector<SteamBlob> steamAt(const SceneSpec& spec, double timeS);

// ---------------------------------------------------------------- timing

struct FrameTime {
    std::int64_t index = 0;   // the camera's sequence number
    double exposureS = 0.0;   // true scene time of the exposure
    std::int64_t monoNs = 0;  // kernel timestamp on the host monotonic clock (with jitter)
};
// Every frame one camera delivers (dropped ones are missing): timing.frames frames, the left at
// i / fps, the right at rightOffsetMs + j (1 + rightDriftPpm 1e-6) / fps, both stamped with
// startNs + exposure + Gaussian jitter (timestampJitterUs).
[[nodiscard]] std::vector<FrameTime> frameSchedule(const SceneSpec& spec, Side side);

// ---------------------------------------------------------------- analytic silhouette

// The exact image x of the two silhouette edges of the bar's lateral surface on image row
// rowPx (pixel centres at integer coordinates): the pixels whose rays are tangent to the
// (infinite) cylinder or cone, found with the exact camera model. The bar's ends are ignored.
struct RowSilhouette {
    bool found = false;
    double leftPx = 0.0;  // smaller x
    double rightPx = 0.0;
};
[[nodiscard]] RowSilhouette silhouetteOnRow(const CameraModel& camera, const BarState& bar, double rowPx);

}  // namespace hotgauge::synth
