// Multi-level 2-D DWT fusion of two registered images: average the approximation band, keep
// the larger-magnitude detail coefficient (the paper's DWT2 / DWT4 / DWT16 comparison methods).
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "study/dwt.h"

namespace hotgauge::fusion {

struct DwtFusionOptions {
    Wavelet wavelet = Wavelet::Db8;
    int levels = 3;                                 // decomposition levels (wavedec2's N), >= 1
    DwtBoundary boundary = DwtBoundary::Symmetric;  // MATLAB's default ("sym")
};

// Thread-bound: one fuser per thread (it owns the coefficient pyramids of both inputs, sized
// once for one image size, so fuse() allocates nothing after the first call). Uses
// cv::parallel_for_ for rows and columns.
class DwtFuser {
  public:
    DwtFuser(cv::Size size, const DwtFusionOptions& options);
    ~DwtFuser();
    DwtFuser(const DwtFuser&) = delete;
    DwtFuser& operator=(const DwtFuser&) = delete;

    // a, b: CV_32F, the fuser's size. fused: CV_32F, same size. Returns "" or why not.
    [[nodiscard]] std::string fuse(const cv::Mat& a, const cv::Mat& b, cv::Mat& fused);

    [[nodiscard]] cv::Size size() const { return size_; }
    [[nodiscard]] const DwtFusionOptions& options() const { return opt_; }

  private:
    struct Impl;
    cv::Size size_;
    DwtFusionOptions opt_;
    std::unique_ptr<Impl> impl_;
};

}  // namespace hotgauge::fusion
