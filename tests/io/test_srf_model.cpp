// The structured random forest edge path: the loader's errors always, the detector itself only
// when a trained model is available (HOTGAUGE_SRF_MODEL=path; the model is not shipped).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/imgproc.hpp>
#include <optional>

#include "config/config.h"
#include "core/measure/edge_map.h"
#include "io/srf_model.h"

namespace hotgauge::io {
namespace {

TEST(SrfModel, MissingAndCorruptFilesAreNamedWithTheirKind) {
    std::shared_ptr<const measure::EdgeMapDetector> d;
    // Text or kind of an error, or what a test expects of none.
    const auto text = [](const std::optional<Error>& e) { return e ? e->text : std::string("(no error)"); };
    const std::optional<Error> missing = loadStructuredForest("/nonexistent/model.yml.gz", d);
    ASSERT_TRUE(missing);
    EXPECT_EQ(missing->kind, ErrorKind::NoInput);
    EXPECT_NE(missing->text.find("no such model file"), std::string::npos) << missing->text;
    // A folder in the file's place is there but unusable.
    const std::optional<Error> folder = loadStructuredForest(::testing::TempDir(), d);
    ASSERT_TRUE(folder);
    EXPECT_EQ(folder->kind, ErrorKind::Data) << folder->text;
    const std::string junk = ::testing::TempDir() + "hotgauge_junk_model.yml";
    std::ofstream(junk) << "%YAML:1.0\nnot: a forest\n";
    const std::optional<Error> err = loadStructuredForest(junk, d);
    ASSERT_TRUE(err);
    EXPECT_EQ(err->kind, ErrorKind::Data);
    EXPECT_NE(err->text.find("not a structured edge detection model"), std::string::npos) << err->text;
    EXPECT_EQ(d, nullptr);
    // A forest with no trees would make OpenCV divide by zero: refused before it gets there.
    std::ofstream(junk) << "%YAML:1.0\noptions:\n  numberOfTrees: 0\n  patchSize: 32\n  stride: 2\n";
    EXPECT_NE(text(loadStructuredForest(junk, d)).find("no options with trees"), std::string::npos);
    std::ofstream(junk, std::ios::binary) << std::string("\x1f\x8b\x08\x00garbage", 12);
    EXPECT_NE(text(loadStructuredForest(junk, d)).find("not a structured edge detection model"),
              std::string::npos);
    EXPECT_EQ(d, nullptr);
}

TEST(SrfModel, FindsTheEdgesOfABlurredBarWhenAModelIsAvailable) {
    const char* path = std::getenv("HOTGAUGE_SRF_MODEL");
    if (!path || !std::filesystem::exists(path)) GTEST_SKIP() << "no trained model (set HOTGAUGE_SRF_MODEL)";
    std::shared_ptr<const measure::EdgeMapDetector> d;
    const std::optional<Error> err = loadStructuredForest(path, d);
    ASSERT_FALSE(err) << err->text;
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

// measurement.srf_model_file: parsed, empty by default (the model-fitted edge locator), and a
// missing or bad file is the start-up error naming the key and the file (the tools and the
// daemon exit with it, 78).
TEST(SrfModel, ConfiguredModelFileIsParsedAndLoadedOrRefusedByName) {
    EXPECT_EQ(config::defaultConfig().measurement.srfModelFile, "");
    const config::ConfigResult r = config::loadConfigString(
        "version: 1\nmeasurement:\n  srf_model_file: /nonexistent/forest.yml.gz\n", "t.yaml");
    ASSERT_TRUE(r.ok()) << r.error;
    EXPECT_EQ(r.config->measurement.srfModelFile, "/nonexistent/forest.yml.gz");

    measure::MeasureOptions o = config::measureOptions(*r.config);
    EXPECT_EQ(o.edgeMap, nullptr);  // config does no I/O: the model is io's to load
    // Missing: the config names a file that is not there, the config's to fix (exit 78).
    const std::optional<Error> err = configureEdgeMap(r.config->measurement.srfModelFile, o);
    ASSERT_TRUE(err);
    EXPECT_EQ(err->kind, ErrorKind::Config);
    EXPECT_NE(err->text.find("measurement.srf_model_file"), std::string::npos) << err->text;
    EXPECT_NE(err->text.find("/nonexistent/forest.yml.gz"), std::string::npos) << err->text;
    EXPECT_EQ(o.edgeMap, nullptr);

    // There but not a model: the file is bad (exit 65).
    const std::string junk = ::testing::TempDir() + "hotgauge_junk_forest.yml";
    std::ofstream(junk) << "%YAML:1.0\nnot: a forest\n";
    const std::optional<Error> bad = configureEdgeMap(junk, o);
    ASSERT_TRUE(bad);
    EXPECT_EQ(bad->kind, ErrorKind::Data);
    EXPECT_NE(bad->text.find(junk), std::string::npos) << bad->text;
    EXPECT_NE(bad->text.find("not a structured edge detection model"), std::string::npos) << bad->text;

    // None configured: no detector, the engine's default edge locator.
    measure::MeasureOptions d = config::measureOptions(config::defaultConfig());
    EXPECT_FALSE(configureEdgeMap(config::defaultConfig().measurement.srfModelFile, d));
    EXPECT_EQ(d.edgeMap, nullptr);

    // A trained model, when one is available, becomes the engine's detector.
    if (const char* path = std::getenv("HOTGAUGE_SRF_MODEL"); path && std::filesystem::exists(path)) {
        ASSERT_FALSE(configureEdgeMap(path, d));
        EXPECT_NE(d.edgeMap, nullptr);
    }
}

}  // namespace
}  // namespace hotgauge::io
