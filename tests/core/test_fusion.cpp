// FFT fusion: agrees with a direct full-spectrum implementation, keeps identical inputs, and
// the mirrored extension keeps border ringing out of the interior.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "tests/support/fft_fusion_reference.h"

namespace hotgauge::testsupport {
namespace {

// Reference: full complex spectra of the mirrored inputs, choice per element, inverse.
cv::Mat referenceFusion(const cv::Mat& a, const cv::Mat& b) {
    auto extend = [](const cv::Mat& x) {
        cv::Mat fx, fy, fxy, top, bottom, out;
        cv::flip(x, fx, 1);
        cv::flip(x, fy, 0);
        cv::flip(x, fxy, -1);
        cv::hconcat(x, fx, top);
        cv::hconcat(fy, fxy, bottom);
        cv::vconcat(top, bottom, out);
        return out;
    };
    cv::Mat ea, eb, fa, fb;
    extend(a).convertTo(ea, CV_64F);
    extend(b).convertTo(eb, CV_64F);
    cv::dft(ea, fa, cv::DFT_COMPLEX_OUTPUT);
    cv::dft(eb, fb, cv::DFT_COMPLEX_OUTPUT);
    for (int r = 0; r < fa.rows; ++r)
        for (int c = 0; c < fa.cols; ++c) {
            cv::Vec2d& x = fa.at<cv::Vec2d>(r, c);
            const cv::Vec2d& y = fb.at<cv::Vec2d>(r, c);
            if (y.dot(y) > x.dot(x)) x = y;
        }
    cv::Mat inv;
    cv::dft(fa, inv, cv::DFT_INVERSE | cv::DFT_SCALE | cv::DFT_REAL_OUTPUT);
    cv::Mat out;
    inv(cv::Rect(0, 0, a.cols, a.rows)).convertTo(out, CV_32F);
    return out;
}

TEST(FusionFft, MatchesFullSpectrumReferenceForOddAndEvenSizes) {
    for (cv::Size sz : {cv::Size(64, 40), cv::Size(45, 31), cv::Size(50, 33)}) {
        cv::Mat a(sz, CV_32F), b(sz, CV_32F);
        cv::randu(a, 0.0, 1.0);
        cv::randn(b, 0.5, 0.3);
        cv::Mat f;
        fuseFftReference(a, b, f);
        const cv::Mat ref = referenceFusion(a, b);
        EXPECT_LT(cv::norm(f, ref, cv::NORM_INF), 2e-5) << sz;
    }
}

TEST(FusionFft, IdenticalInputsComeBackUnchanged) {
    cv::Mat a(37, 52, CV_32F);
    cv::randu(a, 0.0, 1.0);
    cv::Mat f;
    fuseFftReference(a, a, f);
    EXPECT_LT(cv::norm(f, a, cv::NORM_INF), 1e-5);
}

TEST(FusionFft, SharpInputWinsOverBlurredCopy) {
    // The larger-magnitude rule keeps high frequencies from whichever input has them.
    cv::Mat sharp = cv::Mat::zeros(64, 64, CV_32F);
    sharp(cv::Rect(20, 0, 24, 64)).setTo(1.0);
    cv::Mat blurred;
    cv::blur(sharp, blurred, {9, 1}, {-1, -1}, cv::BORDER_REFLECT);
    cv::Mat f;
    fuseFftReference(blurred, sharp, f);
    EXPECT_LT(cv::norm(f, sharp, cv::NORM_INF), 1e-4);
}

}  // namespace
}  // namespace hotgauge::testsupport
