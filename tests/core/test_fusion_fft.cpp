// FFT fusion (DCT-II through a real FFT) against the reference cv::dft fusion on the mirrored
// extension, and FFTW wisdom as strings.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "core/fusion/fft_fusion.h"
#include "tests/support/fft_fusion_reference.h"

namespace hotgauge::fusion {
namespace {

// A bright bar with soft edges, different blur and noise in each input.
void pair(cv::Size size, cv::Mat& a, cv::Mat& b) {
    a = cv::Mat::zeros(size, CV_32F);
    b = cv::Mat::zeros(size, CV_32F);
    cv::rectangle(a, cv::Rect(0, size.height / 3, size.width, size.height / 3), cv::Scalar(200), cv::FILLED);
    b = a.clone();
    cv::GaussianBlur(a, a, cv::Size(0, 0), 1.0);
    cv::GaussianBlur(b, b, cv::Size(0, 0), 3.0);
    cv::Mat na(size, CV_32F), nb(size, CV_32F);
    cv::RNG rng(3);
    rng.fill(na, cv::RNG::NORMAL, 0, 4);
    rng.fill(nb, cv::RNG::NORMAL, 0, 4);
    a += na + 20;
    b += nb + 10;
}

TEST(FftFusion, EqualsTheMirroredCvDftReference) {
    // 96x64: FFTW does every column; 101x57 (57 = 3 * 19) and 60x152 (152 = 8 * 19): the radix-19
    // column pass, odd and even height, odd and even width.
    for (cv::Size size : {cv::Size(96, 64), cv::Size(101, 57), cv::Size(60, 152)}) {
        cv::Mat a, b, ref, mine;
        pair(size, a, b);
        testsupport::fuseFftReference(a, b, ref);
        FftFuser fuser(size, {1, FftPlanEffort::Estimate});
        ASSERT_EQ(fuser.fuse(a, b, mine), "");
        // Both keep, per frequency, the input with the larger magnitude; only float rounding of
        // near-ties and of the transforms differ.
        EXPECT_LE(cv::norm(mine, ref, cv::NORM_INF), 0.05) << size;
        EXPECT_LE(cv::norm(mine, ref, cv::NORM_L2) / std::sqrt(static_cast<double>(a.total())), 1e-3) << size;
    }
}

TEST(FftFusion, FusingAnImageWithItselfGivesItBackAndRepeatedCallsAgree) {
    cv::Mat a, b, f1, f2, self;
    pair(cv::Size(80, 48), a, b);
    FftFuser fuser(a.size(), {2, FftPlanEffort::Estimate});
    ASSERT_EQ(fuser.fuse(a, a, self), "");
    EXPECT_LE(cv::norm(self, a, cv::NORM_INF), 1e-3);
    ASSERT_EQ(fuser.fuse(a, b, f1), "");
    ASSERT_EQ(fuser.fuse(a, b, f2), "");
    EXPECT_EQ(cv::norm(f1, f2, cv::NORM_INF), 0.0);
    cv::Mat wrong(10, 10, CV_32F), out;
    EXPECT_NE(fuser.fuse(a, wrong, out), "");
}

// The radix-p column pass (a prime factor 17..31 of the height) in every build this CPU runs
// (64-byte vectors on AVX-512, 32-byte ones elsewhere: the fusion tests above run only the
// first) against the p-point DFT evaluated in double: forward, the output rows times their
// twiddles; inverse, the input rows times the conjugate twiddles, then the backward DFT. Float
// sums of p terms of size ~1: within 2e-5 of the largest |X| (measured: ~1e-6).
TEST(FftFusion, EveryRadixPassBuildEqualsTheDft) {
    using cf = std::complex<float>;
    using cd = std::complex<double>;
    cv::RNG rng(7);
    int builds = 0;
    for (const detail::RadixBuild& build : detail::radixBuilds()) {
        if (!build.runsHere()) continue;
        ++builds;
        for (int p : {17, 19, 23, 29, 31})
            for (int len : {64, 37})  // a whole block, and a short last one
                for (bool forward : {true, false}) {
                    const double pi = 3.14159265358979323846;
                    std::vector<std::vector<cf>> rows(p, std::vector<cf>(len));
                    std::vector<cf> tw(p);
                    std::vector<float> cosT(p), sinT(p);
                    for (int m = 0; m < p; ++m) {
                        cosT[m] = static_cast<float>(std::cos(2 * pi * m / p));
                        sinT[m] = static_cast<float>(std::sin(2 * pi * m / p));
                        const double phase = rng.uniform(0.0, 2 * pi);
                        tw[m] = cf(static_cast<float>(std::cos(phase)), static_cast<float>(std::sin(phase)));
                        for (cf& x : rows[m]) x = cf(rng.uniform(-1.f, 1.f), rng.uniform(-1.f, 1.f));
                    }
                    std::vector<std::vector<cd>> want(p, std::vector<cd>(len));
                    double largest = 0;
                    for (int c = 0; c < len; ++c)
                        for (int k = 0; k < p; ++k) {
                            cd sum = 0;
                            for (int j = 0; j < p; ++j) {
                                const cd x = forward ? cd(rows[j][c]) : cd(rows[j][c]) * std::conj(cd(tw[j]));
                                sum += x * std::polar(1.0, (forward ? -2 : 2) * pi * j * k / p);
                            }
                            want[k][c] = forward ? sum * cd(tw[k]) : sum;
                            largest = std::max(largest, std::abs(want[k][c]));
                        }
                    std::vector<float*> ptrs(p);
                    for (int k = 0; k < p; ++k) ptrs[k] = reinterpret_cast<float*>(rows[k].data());
                    build.run(ptrs.data(), p, len, tw.data(), cosT.data(), sinT.data(), forward);
                    double worst = 0;
                    for (int k = 0; k < p; ++k)
                        for (int c = 0; c < len; ++c)
                            worst = std::max(worst, std::abs(cd(rows[k][c]) - want[k][c]));
                    EXPECT_LT(worst, 2e-5 * largest) << build.vectors << " p " << p << " len " << len
                                                     << (forward ? " forward" : " inverse");
                }
    }
    EXPECT_GE(builds, 1);
}

TEST(FftFusion, WisdomRoundTripsAsText) {
    { FftFuser fuser(cv::Size(64, 40), {1, FftPlanEffort::Measure}); }
    const std::string w = exportFftWisdom();
    EXPECT_NE(w.find("fftw"), std::string::npos) << w.substr(0, 80);
    EXPECT_TRUE(importFftWisdom(w));
    EXPECT_FALSE(importFftWisdom("not wisdom"));
}

}  // namespace
}  // namespace hotgauge::fusion
