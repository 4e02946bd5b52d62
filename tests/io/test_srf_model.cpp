// The structured random forest edge path: the loader's errors always, the detector itself only
// when a trained model is available (HOTGAUGE_SRF_MODEL=path; the model is not shipped).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/imgproc.hpp>

#include "core/measure/edge_map.h"
#include "io/srf_model.h"

namespace hotgauge::io {
namespace {

TEST(SrfModel, MissingAndCorruptFilesAreNamed) {
    std::shared_ptr<const measure::EdgeMapDetector> d;
    EXPECT_NE(loadStructuredForest("/nonexistent/model.yml.gz", d).find("no such model file"), std::string::npos);
    const std::string junk = ::testing::TempDir() + "hotgauge_junk_model.yml";
    std::ofstream(junk) << "%YAML:1.0\nnot: a forest\n";
    const std::string err = loadStructuredForest(junk, d);
    EXPECT_NE(err.find("not a structured edge detection model"), std::string::npos) << err;
    EXPECT_EQ(d, nullptr);
    // A forest with no trees would make OpenCV divide by zero: refused before it gets there.
    std::ofstream(junk) << "%YAML:1.0\noptions:\n  numberOfTrees: 0\n  patchSize: 32\n  stride: 2\n";
    EXPECT_NE(loadStructuredForest(junk, d).find("no options with trees"), std::string::npos);
    std::ofstream(junk, std::ios::binary) << std::string("\x1f\x8b\x08\x00garbage", 12);
    EXPECT_NE(loadStructuredForest(junk, d).find("not a structured edge detection model"), std::string::npos);
    EXPECT_EQ(d, nullptr);
}

TEST(SrfModel, FindsTheEdgesOfABlurredBarWhenAModelIsAvailable) {
    const char* path = std::getenv("HOTGAUGE_SRF_MODEL");
    if (!path || !std::filesystem::exists(path)) GTEST_SKIP() << "no trained model (set HOTGAUGE_SRF_MODEL)";
    std::shared_ptr<const measure::EdgeMapDetector> d;
    ASSERT_EQ(loadStructuredForest(path, d), "");
    cv::Mat band(96, 256, CV_32F, cv::Scalar(0.05));
    band(cv::Rect(0, 30, 256, 36)).setTo(0.8);
    cv::GaussianBlur(band, band, {0, 0}, 1.0);
    cv::Mat strength;
    d->edgeMap(band, strength);
    cv::Mat column = strength.col(128).clone();
    const std::span<const float> s(column.ptr<float>(), static_cast<size_t>(column.rows));
    const auto top = measure::edgeMapPeak(s, 0, 29.5, 4), bottom = measure::edgeMapPeak(s, 0, 65.5, 4);
    ASSERT_TRUE(top && bottom);
    EXPECT_NEAR(*top, 29.5, 1.0);
    EXPECT_NEAR(*bottom, 65.5, 1.0);
}

}  // namespace
}  // namespace hotgauge::io
