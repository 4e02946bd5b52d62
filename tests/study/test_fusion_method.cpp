// The fusion study's method chooser: names round-trip and every method fuses a pair.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "study/fusion_method.h"

namespace hotgauge::fusion {
namespace {

TEST(FusionMethod, NamesRoundTripAndEveryMethodRuns) {
    cv::Mat a = cv::Mat::zeros(48, 64, CV_32F);
    cv::rectangle(a, cv::Rect(0, 16, 64, 16), cv::Scalar(200), cv::FILLED);
    cv::Mat b, f;
    cv::GaussianBlur(a, b, cv::Size(0, 0), 3.0);
    cv::GaussianBlur(a, a, cv::Size(0, 0), 1.0);
    FuserOptions o;
    o.fft.effort = FftPlanEffort::Estimate;
    for (FusionMethod m : kFusionMethods) {
        EXPECT_EQ(parseMethod(methodName(m)), m);
        Fuser fuser(m, a.size(), o);
        ASSERT_EQ(fuser.fuse(a, b, f), "") << methodName(m);
        EXPECT_EQ(f.size(), a.size());
        // Both inputs have a bar of 200 on 0 (a: blur 1 px, b: 3 px): every method keeps it.
        EXPECT_GT(f.at<float>(24, 32) - f.at<float>(4, 32), 150.0f) << methodName(m);
    }
    EXPECT_FALSE(parseMethod("dwt8"));
}

}  // namespace
}  // namespace hotgauge::fusion
