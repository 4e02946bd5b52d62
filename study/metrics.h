// No-reference fusion metrics of the paper's Tables 1 and 2 (EN, SD, SF, AG, MI, FMI, SCD) on
// 8-bit grey images, with the conventions stated per function (docs/fusion.md).
#pragma once

#include <opencv2/core.hpp>
#include <string>

namespace hotgauge::fusion {

// FMI's feature image: the pixels themselves, or the horizontal derivative that MATLAB's
// `gradient(im)` returns as its first output (Haghighat's 'none' and 'gradient').
enum class FmiFeature { Pixels, Gradient };

struct FusionMetrics {
    double en = 0, sd = 0, sf = 0, ag = 0, mi = 0, fmi = 0, scd = 0;
};

// All inputs: CV_8UC1. Reentrant; the pixel loops of AG and FMI use cv::parallel_for_.
// EN: Shannon entropy of the 256-bin histogram, log2 (bits).
[[nodiscard]] double entropyBits(const cv::Mat& f);
// SD: population standard deviation of the grey values.
[[nodiscard]] double standardDeviation(const cv::Mat& f);
// SF: sqrt(RF^2 + CF^2); RF^2 = sum of squared horizontal neighbour differences / (M (N-1)),
// CF^2 = sum of squared vertical ones / ((M-1) N). Grey levels 0..255.
[[nodiscard]] double spatialFrequency(const cv::Mat& f);
// AG: MATLAB `gradient` (central differences inside, one-sided at the borders); per pixel
// sqrt((gx^2 + gy^2) / 2); summed over all M N pixels and divided by (M-1)(N-1).
[[nodiscard]] double averageGradient(const cv::Mat& f);
// MI: MI(A,F) + MI(B,F) from 256x256 joint histograms, log2.
[[nodiscard]] double mutualInformation(const cv::Mat& a, const cv::Mat& b, const cv::Mat& f);
// FMI: Haghighat & Razian's fast feature mutual information (Fast-FMI, AICT 2014) over w x w
// windows (w odd, default 3), the mean of (FMI(A,F) + FMI(B,F)) / 2 over all whole windows.
[[nodiscard]] double featureMutualInformation(const cv::Mat& a, const cv::Mat& b, const cv::Mat& f,
                                              FmiFeature feature = FmiFeature::Pixels, int window = 3);
// SCD: corr2(F - B, A) + corr2(F - A, B), Pearson over all pixels (exact integer sums, then
// long double). NaN when F equals a source (corr2 of a constant), as in MATLAB.
[[nodiscard]] double sumOfCorrelationDifferences(const cv::Mat& a, const cv::Mat& b, const cv::Mat& f);

// Every metric; FMI with `feature` (pixels by default: the FMI column reported). Returns ""
// or why the images cannot be compared (type, size, smaller than the window).
[[nodiscard]] std::string fusionMetrics(const cv::Mat& a, const cv::Mat& b, const cv::Mat& f,
                                        FusionMetrics& out, FmiFeature feature = FmiFeature::Pixels);

// Float image (grey levels 0..255) to 8 bits as a PNG writer would store it: rounded, saturated.
void toMetricImage(const cv::Mat& image, cv::Mat& out8);

namespace detail {
struct FmiKernel;  // study/fmi_kernel.h
// FMI by one given build of its window kernel (featureMutualInformation uses the widest this CPU
// runs); for the tests, which hold every build that runs here to the definition.
[[nodiscard]] double featureMutualInformationWith(const FmiKernel& kernel, const cv::Mat& a, const cv::Mat& b,
                                                  const cv::Mat& f, FmiFeature feature, int window);
}  // namespace detail

}  // namespace hotgauge::fusion
