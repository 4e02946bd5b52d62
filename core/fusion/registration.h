// The right image on the left image's pixel grid through one virtual board: the chain the
// measurement's fused band uses (left pixel -> ideal -> board homography -> right ideal ->
// right distorted pixel, bilinear, replicated border), over a whole frame or a window of it.
#pragma once

#include <opencv2/core.hpp>

#include "core/camera.h"
#include "core/measure/virtual_boards.h"

namespace hotgauge::fusion {

// Sampling map (CV_32FC2, absolute right-image pixels) for the left-image window `roi`.
// Depends only on the cameras and the board: build once per board, reuse for every frame.
void registrationMap(const CameraModel& left, const CameraModel& right, const measure::VirtualBoard& board,
                     const cv::Rect& roi, cv::Mat& map);

// right sampled through `map` (bilinear, border replicated, as in measure.cpp's band).
void applyRegistration(const cv::Mat& right, const cv::Mat& map, cv::Mat& registered);

}  // namespace hotgauge::fusion
