// Small image conversions shared by calibration and measurement.
#pragma once

#include <opencv2/core.hpp>

namespace hotgauge {

// Colour (BGR or BGRA) to grey at the same depth; grey images pass through unchanged (shared).
void toGrey(const cv::Mat& image, cv::Mat& grey);

}  // namespace hotgauge
