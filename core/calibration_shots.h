// The whole calibration from a set of shot images: board detection, intrinsics per camera (or
// given ones), the two board shots, and the station fit. Images arrive through loaders so the
// caller decides where they come from (files, a renderer) and only one is in memory at a time.
#pragma once

#include <array>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "core/calibration.h"

namespace hotgauge::calib {

struct ShotImage {
    std::string name;   // recorded in the calibration (e.g. the path relative to the shots folder)
    std::string where;  // named in messages (e.g. the full path); empty = name
    // Fills the image or returns an error message (which is passed on unchanged).
    std::function<std::string(cv::Mat&)> load;
};

struct ShotSet {
    std::array<std::vector<ShotImage>, 2> intrinsics;  // by sideIndex; unused when given
    std::array<std::optional<Intrinsics>, 2> givenIntrinsics;
    std::array<std::optional<cv::Size>, 2> expectedSize;  // e.g. from the config
    std::array<ShotImage, 2> low, high;
};

struct ShotOptions {
    BoardSpec board;
    std::optional<double> givenLowHeightMm, givenHighHeightMm;
    double separationToleranceMm = 3.0;
    std::optional<double> givenCameraHeightMm;  // see StationInput
    double cameraHeightToleranceMm = 50.0;
    bool acceptHeightMismatch = false;
    IntrinsicsOptions intrinsics;
    std::function<void(const std::string&)> progress;  // one line per step; may be empty
};

enum class ShotError {
    None,
    BadImage,        // an image that cannot be read or has the wrong size
    Failed,          // board not found in a board shot, too few intrinsics views, station fit failed
    HeightMismatch,  // the fit disagrees with the given plant heights (not accepted)
};

struct ShotCalibration {
    ShotError errorKind = ShotError::None;
    std::string error;  // names the image where one is to blame
    StationCalibration calibration;
    [[nodiscard]] bool ok() const { return errorKind == ShotError::None; }
};

// Runs everything; intrinsics bookkeeping (source, views used and rejected with reasons, RMS)
// is filled into the calibration's cameras. Reentrant.
[[nodiscard]] ShotCalibration calibrateShots(const ShotSet& shots, const ShotOptions& options);

}  // namespace hotgauge::calib
