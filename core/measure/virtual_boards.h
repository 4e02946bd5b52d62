// Virtual checkerboards between the low and high calibration boards, and the homographies
// they give: right image -> left image, and left image -> board plane in millimetres.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "core/calibration.h"

namespace hotgauge::measure {

enum class BoardInterpolation {
    Image,  // the paper's eq. 2: corners interpolated linearly in (undistorted) image space
    Exact,  // the board's 3-D pose interpolated between the two positions, corners projected
};

// One board at fraction lambda of the way from the low (0) to the high (1) position.
struct VirtualBoard {
    double lambda = 0.0;
    double heightMm = 0.0;                  // world z of the board's centre (low surface = 0)
    std::vector<cv::Point2d> cornersPx[2];  // undistorted (ideal pinhole) pixels, by sideIndex
    cv::Matx33d rightToLeft;                // undistorted right px -> undistorted left px
    cv::Matx33d leftToBoardMm;              // undistorted left px -> board (x, y) in mm
    cv::Point2d middleLeftPx;               // the board's middle point in the left image
};

// Builds the board at lambda (any real value; outside [0, 1] extrapolates).
[[nodiscard]] VirtualBoard makeVirtualBoard(const calib::StationCalibration& cal, double lambda,
                                            BoardInterpolation mode);

// A set of boards, built once at start (nothing is re-estimated per frame), evenly spaced in lambda.
class VirtualBoardSet {
  public:
    VirtualBoardSet() = default;
    VirtualBoardSet(const calib::StationCalibration& cal, int count, double lambdaMin, double lambdaMax,
                    BoardInterpolation mode);
    [[nodiscard]] int size() const { return static_cast<int>(boards_.size()); }
    [[nodiscard]] const VirtualBoard& operator[](int i) const { return boards_[static_cast<size_t>(i)]; }
    [[nodiscard]] double lambdaOf(int i) const { return boards_[static_cast<size_t>(i)].lambda; }
    // The board between two cached neighbours for a continuous lambda: corners interpolated,
    // homographies blended element-wise after normalisation (no estimation per frame; the
    // difference from a board built at that lambda is measured in tests/core/test_virtual_boards).
    [[nodiscard]] VirtualBoard interpolate(double lambda) const;
    // The same into `out`, whose corner vectors keep their capacity (the engine's per-pair board).
    void interpolate(double lambda, VirtualBoard& out) const;

  private:
    std::vector<VirtualBoard> boards_;
};

// Pose of the virtual board at lambda in the world frame: translation interpolated linearly,
// rotation along the geodesic between the two boards' orientations.
[[nodiscard]] Pose interpolateBoardPose(const Pose& low, const Pose& high, double lambda);

}  // namespace hotgauge::measure
