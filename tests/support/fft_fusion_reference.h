// The reference FFT fusion (the paper's Algorithm 2 with OpenCV's cv::dft on the mirrored images):
// per frequency keep the magnitude and phase of whichever input has the larger magnitude. The
// product's fuser (core/fusion/fft_fusion.h) is tested and benchmarked against it.
#pragma once

#include <opencv2/core.hpp>

namespace hotgauge::testsupport {

// a, b: CV_32F, same size. The inputs are extended by mirroring before the transform so the
// periodic DFT sees no jump at the borders (a jump would ring into the bar); the result is
// cropped back. Output CV_32F, same size.
void fuseFftReference(const cv::Mat& a, const cv::Mat& b, cv::Mat& fused);

}  // namespace hotgauge::testsupport
