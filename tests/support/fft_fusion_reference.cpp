// FFT fusion: mirrored extension, forward DFTs, per-coefficient larger-magnitude choice, inverse.
#include "tests/support/fft_fusion_reference.h"

#include <cmath>
#include <opencv2/core.hpp>

namespace hotgauge::testsupport {

namespace {

// [x | flip(x)] over [flip(x) ...]: an even extension, continuous across every border.
void mirrorExtend(const cv::Mat& src, cv::Mat& dst) {
    cv::Mat top, bottom;
    cv::Mat fx, fy, fxy;
    cv::flip(src, fx, 1);
    cv::flip(src, fy, 0);
    cv::flip(src, fxy, -1);
    cv::hconcat(src, fx, top);
    cv::hconcat(fy, fxy, bottom);
    cv::vconcat(top, bottom, dst);
}

}  // namespace

void fuseFftReference(const cv::Mat& a, const cv::Mat& b, cv::Mat& fused) {
    CV_Assert(a.type() == CV_32F && b.type() == CV_32F && a.size() == b.size());
    cv::Mat ea, eb, fa, fb;
    mirrorExtend(a, ea);
    mirrorExtend(b, eb);
    // Real input, CCS-packed output: the conjugate-symmetric half is never stored.
    cv::dft(ea, fa, 0);
    cv::dft(eb, fb, 0);
    // Walk the CCS layout: column 0 (and the last column for even widths) holds real/imag
    // pairs down the rows; elsewhere each row holds (re, im) pairs along the columns.
    const int rows = fa.rows, cols = fa.cols;
    auto pick = [](float& ra, float& ia, float rb, float ib) {
        if (rb * rb + ib * ib > ra * ra + ia * ia) ra = rb, ia = ib;
    };
    auto pickReal = [](float& ra, float rb) {
        if (std::abs(rb) > std::abs(ra)) ra = rb;
    };
    const int specialCols = (cols % 2 == 0) ? 2 : 1;
    for (int sc = 0; sc < specialCols; ++sc) {
        const int c = sc == 0 ? 0 : cols - 1;
        pickReal(fa.at<float>(0, c), fb.at<float>(0, c));
        int r = 1;
        for (; r + 1 < rows; r += 2)
            pick(fa.at<float>(r, c), fa.at<float>(r + 1, c), fb.at<float>(r, c), fb.at<float>(r + 1, c));
        if (r < rows) pickReal(fa.at<float>(r, c), fb.at<float>(r, c));
    }
    const int cEnd = (cols % 2 == 0) ? cols - 1 : cols;
    for (int r = 0; r < rows; ++r) {
        float* pa = fa.ptr<float>(r);
        const float* pb = fb.ptr<float>(r);
        for (int c = 1; c + 1 < cEnd; c += 2) pick(pa[c], pa[c + 1], pb[c], pb[c + 1]);
    }
    cv::Mat full;
    cv::dft(fa, full, cv::DFT_INVERSE | cv::DFT_SCALE | cv::DFT_REAL_OUTPUT);
    full(cv::Rect(0, 0, a.cols, a.rows)).copyTo(fused);
}

}  // namespace hotgauge::testsupport
