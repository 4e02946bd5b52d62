// `hotgauge synth` -> `calibrate` -> `measure` end to end through the real binary on a small
// scene, and what each bad input gets.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "tests/support/station.h"
#include "tests/support/tool_run.h"

namespace hotgauge {
namespace {

namespace fs = std::filesystem;
using testsupport::quote;
using testsupport::readCsv;
using testsupport::readText;
using testsupport::runTool;

class MeasureTool : public ::testing::Test {
  protected:
    // The shared station's small scene: 1352x760 cameras (focal scaled), 6 frames from cameras that
    // drop a frame now and then so pairing has work to do. One folder per process: ctest runs each
    // test case as its own process, in parallel.
    static void SetUpTestSuite() {
        dir_ = testsupport::freshTempDir("measure_tool");
        // The shared station's calibration and its cameras dropping frames (tests/support/station.h).
        ASSERT_TRUE(testsupport::copyReplayFromStation(dir_, "dropping/recording"));
    }
    static void TearDownTestSuite() { fs::remove_all(dir_); }
    // The suite's recording copied to `rec` with one right frame (the last listed) cut to 100 bytes;
    // that frame.
    static std::string copyWithATruncatedFrame(const std::string& rec) {
        fs::remove_all(rec);
        fs::copy(dir_ + "/recording", rec, fs::copy_options::recursive);
        std::string victim;
        for (const auto& e : fs::directory_iterator(rec + "/right")) victim = e.path().string();
        fs::resize_file(victim, 100);
        return victim;
    }
    static std::string dir_;
};
std::string MeasureTool::dir_;

TEST_F(MeasureTool, WritesOneRowPerPairWithDiametersNearTheTruth) {
    const std::string csv = dir_ + "/out.csv";
    const auto r = runTool("measure --calibration " + quote(dir_ + "/cal.yaml") + " --recording " +
                           quote(dir_ + "/recording") + " --csv " + quote(csv));
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const auto rows = readCsv(csv);
    ASSERT_GE(rows.size(), 2u);
    EXPECT_EQ(readText(csv).substr(0, readText(csv).find('\n')),
              "timestamp_ns,left_index,right_index,diameter_mm,diameter_planar_mm,height_mm,qr,profiles,"
              "spread_mm,valid,"
              "time_utc,diameter_sigma_mm,height_sigma_mm");
    const auto truth = readCsv(dir_ + "/recording/truth.csv");
    int valid = 0;
    for (size_t i = 1; i < rows.size(); ++i) {
        ASSERT_EQ(rows[i].size(), 13u);
        EXPECT_EQ(rows[i][10], "") << "a recording has no wall clock: time_utc is empty";
        EXPECT_EQ(rows[i][1], rows[i][2]) << "offset 4 ms at 30 fps: a pair is one exposure slot";
        if (rows[i][9] != "1") continue;
        ++valid;
        // Each valid diameter with its uncertainty: a number, within the engine's limit
        // (measurement.max_diameter_sigma_mm, 0.25 mm by default), as is the height's.
        EXPECT_GT(std::stod(rows[i][11]), 0.0) << "row " << i;
        EXPECT_LE(std::stod(rows[i][11]), 0.25) << "row " << i;
        EXPECT_GT(std::stod(rows[i][12]), 0.0) << "row " << i;
        // At half resolution (5 mm per pixel) the diameter is still well inside a millimetre.
        EXPECT_NEAR(std::stod(rows[i][3]), 190.0, 0.6) << "row " << i;
        EXPECT_NEAR(std::stod(rows[i][5]), 250.0, 3.0) << "row " << i;
        // The planar method is inflated by the viewing angle (docs/physics.md, "Viewing angle"): a few mm.
        EXPECT_GT(std::stod(rows[i][4]), 193.0);
    }
    EXPECT_EQ(valid, static_cast<int>(rows.size()) - 1);
    EXPECT_NE(r.out.find("against ground truth"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("unpaired frames"), std::string::npos);
    (void)truth;
}

TEST_F(MeasureTool, BadInputsGetClearErrorsAndNoCsv) {
    const std::string csv = dir_ + "/bad.csv";
    const std::string cal = quote(dir_ + "/cal.yaml"), rec = quote(dir_ + "/recording");
    // Missing arguments and unknown options: 64.
    EXPECT_EQ(runTool("measure --recording " + rec + " --csv " + quote(csv)).exitCode, 64);
    EXPECT_EQ(runTool("measure --calibration " + cal + " --recording " + rec + " --csv x --speed 3").exitCode,
              64);
    // Missing recording: 66, named.
    auto r = runTool("measure --calibration " + cal + " --recording " + quote(dir_ + "/nowhere") + " --csv " +
                     quote(csv));
    EXPECT_EQ(r.exitCode, 66);
    EXPECT_NE(r.err.find("nowhere: recording folder not found"), std::string::npos) << r.err;
    // No calibration file: 66.
    r = runTool("measure --calibration " + quote(dir_ + "/none.yaml") + " --recording " + rec + " --csv " +
                quote(csv));
    EXPECT_EQ(r.exitCode, 66);
    EXPECT_NE(r.err.find("none.yaml: no such calibration file"), std::string::npos) << r.err;
    // A damaged calibration: 65, with file:line:column.
    std::ofstream(dir_ + "/broken_cal.yaml") << "format: hotgauge-calibration\nversion: 7\n";
    r = runTool("measure --calibration " + quote(dir_ + "/broken_cal.yaml") + " --recording " + rec +
                " --csv " + quote(csv));
    EXPECT_EQ(r.exitCode, 65);
    EXPECT_NE(r.err.find("broken_cal.yaml:"), std::string::npos) << r.err;
    // A bad config: 78.
    std::ofstream(dir_ + "/bad.yaml") << "version: 1\nmeasurement:\n  virtual_board_count: 1\n";
    r = runTool("measure --calibration " + cal + " --recording " + rec + " --csv " + quote(csv) +
                " --config " + quote(dir_ + "/bad.yaml"));
    EXPECT_EQ(r.exitCode, 78);
    EXPECT_NE(r.err.find("measurement.virtual_board_count"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(csv));
}

TEST_F(MeasureTool, ABrokenFrameIsNamedAndNoDiameterIsWritten) {
    const std::string rec = dir_ + "/broken_rec";
    const std::string victim = copyWithATruncatedFrame(rec);
    const std::string csv = dir_ + "/broken.csv";
    const auto r = runTool("measure --calibration " + quote(dir_ + "/cal.yaml") + " --recording " +
                           quote(rec) + " --csv " + quote(csv));
    EXPECT_EQ(r.exitCode, 65);
    EXPECT_NE(r.err.find(fs::path(victim).filename().string()), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("cannot decode"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(csv));
}

// The exit code follows the kind of error, never its wording: a broken frame of a recording named
// (relatively) "cannot..." is still bad data, and a CSV that cannot be written is 73.
TEST_F(MeasureTool, TheExitCodeFollowsTheKindOfErrorNotItsWords) {
    (void)copyWithATruncatedFrame(dir_ + "/cannot_rec");
    auto r = testsupport::runCommand("cd " + quote(dir_) + " && " + quote(HOTGAUGE_TOOL) +
                                     " measure --calibration cal.yaml --recording cannot_rec --csv out2.csv");
    EXPECT_EQ(r.exitCode, 65) << r.err;
    EXPECT_EQ(r.err.find("hotgauge measure: cannot_rec/right/"), 0u) << r.err;
    EXPECT_FALSE(fs::exists(dir_ + "/out2.csv"));

    r = runTool("measure --calibration " + quote(dir_ + "/cal.yaml") + " --recording " +
                quote(dir_ + "/recording") + " --csv " + quote(dir_ + "/no/such/folder/out.csv"));
    EXPECT_EQ(r.exitCode, 73) << r.err;
    EXPECT_NE(r.err.find("no/such/folder/out.csv"), std::string::npos) << r.err;
}

// The edge model a config names: missing is the config's to fix (78), there but no model the
// file's (65); both named by their key.
TEST_F(MeasureTool, AnEdgeModelIsAConfigErrorWhenMissingAndADataErrorWhenBroken) {
    const std::string cal = quote(dir_ + "/cal.yaml"), rec = quote(dir_ + "/recording");
    std::ofstream(dir_ + "/junk_forest.yml") << "%YAML:1.0\nnot: a forest\n";
    for (const auto& [model, code] :
         {std::pair<std::string, int>{"no_forest.yml.gz", 78}, {"junk_forest.yml", 65}}) {
        const std::string config = dir_ + "/with_" + model + ".yaml";
        std::ofstream(config) << "version: 1\nmeasurement:\n  srf_model_file: '" << dir_ << "/" << model
                              << "'\n";
        const auto r = runTool("measure --calibration " + cal + " --recording " + rec + " --csv " +
                               quote(dir_ + "/model.csv") + " --config " + quote(config));
        EXPECT_EQ(r.exitCode, code) << model << ": " << r.err;
        EXPECT_NE(r.err.find("measurement.srf_model_file: " + dir_ + "/" + model), std::string::npos)
            << r.err;
    }
    EXPECT_FALSE(fs::exists(dir_ + "/model.csv"));
}

TEST_F(MeasureTool, ACalibrationForOtherCamerasIsRefused) {
    // Calibrate a full-size scene's shots? Too slow here: a recording of another size instead.
    const std::string rec = dir_ + "/other_size";
    const auto synth = runTool("synth --out " + quote(rec) + " --size 676x380 --frames 2 --no-shots");
    ASSERT_EQ(synth.exitCode, 0) << synth.err;
    const auto r = runTool("measure --calibration " + quote(dir_ + "/cal.yaml") + " --recording " +
                           quote(rec + "/recording") + " --csv " + quote(dir_ + "/other.csv"));
    EXPECT_EQ(r.exitCode, 65);
    EXPECT_NE(r.err.find("676x380 but the calibration's left camera is 1352x760"), std::string::npos)
        << r.err;
}

}  // namespace
}  // namespace hotgauge
