// Internal to core/fusion: the separable DWT kernels behind dwt2/idwt2 and DwtFuser, on
// preallocated buffers (one scratch line set per stripe, so nothing is allocated per call).
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "study/dwt.h"

namespace hotgauge::fusion::detail {

inline constexpr int kStripes = 16;  // row stripes handed to cv::parallel_for_

template <typename T>
struct LineScratch {
    std::vector<T> ext, ev, od, a, d, x0, x1;
};

template <typename T>
struct DwtWorkspace {
    LineScratch<T> lines[kStripes];
    cv::Mat lo, hi;  // between the row and column passes
    // Sizes every buffer for a level whose larger input side is `maxLen` (no-op when big enough).
    void reserve(int maxLen, int taps);
};

// One forward level of x (R x C, depth of T) into out (bands created with dwtLength sizes).
template <typename T>
void forwardLevel(const cv::Mat& x, const WaveletFilters& f, DwtBoundary b, Dwt2Bands& out,
                  DwtWorkspace<T>& ws);

// One inverse level; x gets idwtLength of the bands' size, unless `crop` (rows, cols) is
// smaller: then only that top-left part is produced (waverec2's trimming of odd sizes).
template <typename T>
void inverseLevel(const Dwt2Bands& in, const WaveletFilters& f, DwtBoundary b, cv::Size crop, cv::Mat& x,
                  DwtWorkspace<T>& ws);

}  // namespace hotgauge::fusion::detail
