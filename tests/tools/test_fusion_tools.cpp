// `hotgauge fuse`, `metrics` and `evaluate` through the real binary: outputs, JSON keys, and
// what each bad input gets.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "tests/support/station.h"
#include "tests/support/tool_run.h"

namespace hotgauge {
namespace {

namespace fs = std::filesystem;
using testsupport::quote;
using testsupport::readText;
using testsupport::runTool;

class FusionTools : public ::testing::Test {
  protected:
    void SetUp() override {
        dir_ = testsupport::freshTempDir("fusion_tools_" + testsupport::currentTestName());
        cv::Mat a(120, 160, CV_8U, cv::Scalar(20)), b;
        cv::rectangle(a, cv::Rect(0, 40, 160, 40), cv::Scalar(200), cv::FILLED);
        cv::GaussianBlur(a, b, cv::Size(0, 0), 3.0);
        cv::Mat n(a.size(), CV_8U);
        cv::randu(n, 0, 8);
        a += n;
        cv::imwrite(dir_ + "/a.png", a);
        cv::imwrite(dir_ + "/b.png", b);
        cv::imwrite(dir_ + "/small.png", cv::Mat(60, 80, CV_8U, cv::Scalar(1)));
        wisdom_ = " --wisdom " + quote(dir_ + "/wisdom");
    }
    std::string p(const std::string& name) const { return quote(dir_ + "/" + name); }
    std::string dir_, wisdom_;
};

TEST_F(FusionTools, EveryMethodFusesAndMetricsPrintsEveryKey) {
    for (const char* m : {"fft", "dwt2", "dwt4", "dwt16"}) {
        const std::string out = std::string("f_") + m + ".png";
        const auto r = runTool(std::string("fuse --method ") + m + " " + p("a.png") + " " + p("b.png") +
                               " --out " + p(out) + wisdom_);
        ASSERT_EQ(r.exitCode, 0) << m << ": " << r.err;
        const cv::Mat f = cv::imread(dir_ + "/" + out, cv::IMREAD_UNCHANGED);
        ASSERT_EQ(f.size(), cv::Size(160, 120)) << m;
        EXPECT_EQ(f.type(), CV_8UC1);
        const auto j = runTool("metrics " + p("a.png") + " " + p("b.png") + " " + p(out) + " --json");
        ASSERT_EQ(j.exitCode, 0) << j.err;
        for (const char* key : {"\"EN\"", "\"SD\"", "\"SF\"", "\"AG\"", "\"MI\"", "\"FMI\"", "\"SCD\""})
            EXPECT_NE(j.out.find(key), std::string::npos) << m << " " << key << ": " << j.out;
        EXPECT_EQ(j.out.front(), '{');
    }
    EXPECT_TRUE(fs::exists(dir_ + "/wisdom")) << "fft stores FFTW wisdom for the next start";
    const auto text = runTool("metrics " + p("a.png") + " " + p("b.png") + " " + p("f_fft.png") +
                              " --fmi-feature gradient");
    ASSERT_EQ(text.exitCode, 0) << text.err;
    EXPECT_NE(text.out.find("FMI"), std::string::npos);
    EXPECT_NE(text.out.find("gradient"), std::string::npos);
}

TEST_F(FusionTools, BadInputsGetTheirExitCodes) {
    EXPECT_EQ(
        runTool("fuse --method dwt8 " + p("a.png") + " " + p("b.png") + " --out " + p("x.png")).exitCode, 64);
    EXPECT_EQ(runTool("fuse " + p("a.png") + " " + p("b.png")).exitCode, 64) << "--out is required";
    EXPECT_EQ(runTool("fuse " + p("a.png") + " " + p("nope.png") + " --out " + p("x.png")).exitCode, 66);
    EXPECT_EQ(runTool("fuse " + p("a.png") + " " + p("small.png") + " --out " + p("x.png")).exitCode, 65);
    EXPECT_EQ(runTool("metrics " + p("a.png") + " " + p("b.png")).exitCode, 64);
    EXPECT_EQ(runTool("metrics " + p("a.png") + " " + p("b.png") + " " + p("small.png")).exitCode, 65);
    EXPECT_EQ(runTool("metrics " + p("a.png") + " " + p("b.png") + " " + p("b.png") + " --fmi-feature dct")
                  .exitCode,
              64);
    EXPECT_EQ(runTool("evaluate --calibration " + p("none.yaml") + " --recording " + p("none") +
                      " --report " + p("r"))
                  .exitCode,
              66);
}

TEST(EvaluateTool, WritesTheReportCsvAndFigureForASyntheticRecording) {
    const std::string dir = testsupport::freshTempDir("evaluate_tool");
    // The shared station's calibration and recording (tests/support/station.h), read in place.
    const std::string station = testsupport::station();
    ASSERT_FALSE(station.empty());
    const auto r = runTool("evaluate --calibration " + quote(station + "/cal.yaml") + " --recording " +
                           quote(station + "/recording") + " --frames 1 --report " + quote(dir + "/report") +
                           " --wisdom " + quote(dir + "/wisdom"));
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const std::string md = readText(dir + "/report/report.md");
    EXPECT_NE(md.find("Table 1"), std::string::npos);
    EXPECT_NE(md.find("Table 2"), std::string::npos);
    EXPECT_NE(md.find("| FFT | DWT2 | DWT4 | DWT16 |"), std::string::npos) << md;
    EXPECT_NE(md.find("**"), std::string::npos) << "best values marked";
    const std::string csv = readText(dir + "/report/metrics.csv");
    EXPECT_EQ(csv.substr(0, csv.find('\n')), "image,EN,SD,SF,AG,MI,FMI,SCD,fusion_ms");
    EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 7) << csv;  // header + left, right, 4 methods
    const cv::Mat fig = cv::imread(dir + "/report/figure.png", cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(fig.empty());
    EXPECT_GT(fig.cols, 3 * fig.rows) << "four panels side by side";
}

}  // namespace
}  // namespace hotgauge
