// Ground truth of the synthetic station and the calibration shots it renders.
// (Contract between the renderer and its users; implemented in core/synth/.)
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "core/camera.h"
#include "core/scene_spec.h"
#include "core/side.h"

namespace hotgauge::synth {

// The true camera of one side (intrinsics and pose in the synthetic world frame).
[[nodiscard]] CameraModel trueCamera(const SceneSpec& spec, Side side);

// Board frame (the contract for calibration too): origin at inner corner 0, which is the inner
// corner of the outer corner square that is black; x along the rows (innerCornersX corners,
// spacing squareMm), y along the columns (innerCornersY corners); z = x cross y points into the
// board, away from the side it is seen from (OpenCV's object-point convention).
// Returned as a Pose mapping board coordinates to synthetic world coordinates.
[[nodiscard]] Pose trueBoardToWorld(const SceneSpec& spec, bool high);

// The hand-held board poses (board -> world) of the intrinsics shots of one camera.
[[nodiscard]] std::vector<Pose> intrinsicBoardPoses(const SceneSpec& spec, Side side);

// Rendered calibration shots (same sensor model as the recording).
[[nodiscard]] std::vector<cv::Mat> renderIntrinsicShots(const SceneSpec& spec, Side side);
[[nodiscard]] cv::Mat renderBoardShot(const SceneSpec& spec, bool high, Side side);

}  // namespace hotgauge::synth
