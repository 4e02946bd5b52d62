// Frequency-domain fusion of two registered images (the paper's Algorithm 2): per frequency keep
// the magnitude and phase of whichever input has the larger magnitude.
#pragma once

#include <opencv2/core.hpp>

namespace hotgauge::measure {

// a, b: CV_32F, same size. The inputs are extended by mirroring before the transform so the
// periodic DFT sees no jump at the borders (a jump would ring into the bar); the result is
// cropped back. Output CV_32F, same size.
void fuseFft(const cv::Mat& a, const cv::Mat& b, cv::Mat& fused);

}  // namespace hotgauge::measure
