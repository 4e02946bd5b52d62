// `hotgauge check-config` against what hotgauged checks at start: the files a config names (the
// shared station's calibration and recording, damaged copies, missing ones), addresses, low ports.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "tests/support/station.h"
#include "tests/support/tool_run.h"

namespace hotgauge {
namespace {

namespace fs = std::filesystem;
using testsupport::quote;
using testsupport::runTool;
using testsupport::ToolRun;

class CheckConfigFiles : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        dir_ = testsupport::freshTempDir("check_config");
        fs::create_directories(dir_ + "/empty");
        ASSERT_TRUE(testsupport::copyReplayFromStation(dir_));
        // A calibration cut in the middle, as a full disk or an interrupted copy leaves it.
        const std::string text = testsupport::readText(dir_ + "/cal.yaml");
        std::ofstream(dir_ + "/cut.yaml") << text.substr(0, text.size() / 2);
    }
    static void TearDownTestSuite() { fs::remove_all(dir_); }

    // check-config of a config made of `yaml` (after "version: 1"), with extra options.
    static ToolRun check(const std::string& yaml, const std::string& options = "") {
        const std::string path = dir_ + "/hg.yaml";
        std::ofstream(path) << "version: 1\n" << yaml;
        return runTool("check-config " + quote(path) + (options.empty() ? "" : " " + options));
    }
    static std::string dir_;
};
std::string CheckConfigFiles::dir_;

TEST_F(CheckConfigFiles, AConfigWhoseFilesAreThereAndReadIsOk) {
    const ToolRun r = check("station: {calibration_file: " + dir_ +
                            "/cal.yaml}\nsource: {camera_mode: replay, replay_dir: " + dir_ +
                            "/recording}\noutput: {csv_file: " + dir_ + "/m.csv}\n");
    EXPECT_EQ(r.exitCode, 0) << r.err;
    EXPECT_EQ(r.out, dir_ + "/hg.yaml: ok\n");
    EXPECT_EQ(r.err, "");
}

TEST_F(CheckConfigFiles, AMissingOrCorruptCalibrationFails) {
    ToolRun r = check("station: {calibration_file: " + dir_ + "/nowhere.yaml}\n");
    EXPECT_EQ(r.exitCode, 78);
    EXPECT_NE(r.err.find("hg.yaml: station.calibration_file: " + dir_ + "/nowhere.yaml: no such file"),
              std::string::npos)
        << r.err;
    EXPECT_EQ(r.out, "");
    r = check("station: {calibration_file: " + dir_ + "/cut.yaml}\n");
    EXPECT_EQ(r.exitCode, 78);
    EXPECT_NE(r.err.find("station.calibration_file: " + dir_ + "/cut.yaml"), std::string::npos) << r.err;
    // Away from the machine the files are not looked at.
    r = check("station: {calibration_file: " + dir_ + "/nowhere.yaml}\n", "--no-files");
    EXPECT_EQ(r.exitCode, 0) << r.err;
}

TEST_F(CheckConfigFiles, LiveCamerasOfAnotherSizeThanTheCalibrationFail) {
    const ToolRun r = check("station: {calibration_file: " + dir_ +
                            "/cal.yaml}\nsource: {camera_mode: v4l2}\n"
                            "cameras:\n  left: {width_px: 640, height_px: 480, device_path: /dev/video0}\n"
                            "  right: {width_px: 640, height_px: 480, device_path: /dev/video1}\n");
    EXPECT_EQ(r.exitCode, 78);
    EXPECT_NE(r.err.find("cameras.left: 640x480 but " + dir_ + "/cal.yaml is for 1352x760"),
              std::string::npos)
        << r.err;
    EXPECT_NE(r.err.find("cameras.right: 640x480"), std::string::npos) << r.err;
}

TEST_F(CheckConfigFiles, CamerasOtherThanSyntheticWithoutACalibrationFailEvenWithoutFiles) {
    const ToolRun r =
        check("source: {camera_mode: replay, replay_dir: " + dir_ + "/recording}\n", "--no-files");
    EXPECT_EQ(r.exitCode, 78);
    EXPECT_NE(r.err.find("station.calibration_file: empty, but camera_mode replay needs a calibration"),
              std::string::npos)
        << r.err;
}

TEST_F(CheckConfigFiles, AReplayFolderThatIsNoRecordingFails) {
    ToolRun r = check("station: {calibration_file: " + dir_ +
                      "/cal.yaml}\nsource: {camera_mode: replay, replay_dir: " + dir_ + "/empty}\n");
    EXPECT_EQ(r.exitCode, 78);
    EXPECT_NE(r.err.find("source.replay_dir: "), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(dir_ + "/empty"), std::string::npos) << r.err;
    r = check("station: {calibration_file: " + dir_ +
              "/cal.yaml}\nsource: {camera_mode: replay, replay_dir: " + dir_ + "/gone}\n");
    EXPECT_EQ(r.exitCode, 78);
    EXPECT_NE(r.err.find("source.replay_dir: " + dir_ + "/gone: no such folder"), std::string::npos) << r.err;
}

TEST_F(CheckConfigFiles, AMissingEdgeModelOrCsvFolderFails) {
    ToolRun r = check("measurement: {srf_model_file: " + dir_ + "/forest.yml.gz}\n");
    EXPECT_EQ(r.exitCode, 78);
    EXPECT_NE(r.err.find("measurement.srf_model_file: "), std::string::npos) << r.err;
    r = check("output: {csv_file: " + dir_ + "/no/such/dir/m.csv}\n");
    EXPECT_EQ(r.exitCode, 78);
    EXPECT_NE(r.err.find("output.csv_file: " + dir_ + "/no/such/dir: no such folder"), std::string::npos)
        << r.err;
}

TEST_F(CheckConfigFiles, AStateDirThatIsAFileFailsUnlessOptional) {
    std::ofstream(dir_ + "/a_file") << "not a folder\n";
    ToolRun r = check("station: {state_dir: " + dir_ + "/a_file}\n");
    EXPECT_EQ(r.exitCode, 78);
    EXPECT_NE(
        r.err.find("station.state_dir: " + dir_ + "/a_file is a file, not a folder: hotgauged would exit 73"),
        std::string::npos)
        << r.err;
    r = check("station: {state_dir: " + dir_ + "/a_file/below}\n");  // cannot be made under a file
    EXPECT_EQ(r.exitCode, 78);
    EXPECT_NE(r.err.find("does not exist and cannot be made in " + dir_ + "/a_file"), std::string::npos)
        << r.err;
    r = check("station: {state_dir: " + dir_ + "/a_file, state_dir_mode: optional}\n");
    EXPECT_EQ(r.exitCode, 0) << r.err;
    EXPECT_NE(r.err.find("station.state_dir: note: "), std::string::npos) << r.err;
    // A folder, or one the daemon can make, is fine; check-config makes nothing.
    r = check("station: {state_dir: " + dir_ + "/empty}\n");
    EXPECT_EQ(r.exitCode, 0) << r.err;
    r = check("station: {state_dir: " + dir_ + "/new/state}\n");
    EXPECT_EQ(r.exitCode, 0) << r.err;
    EXPECT_FALSE(fs::exists(dir_ + "/new"));
}

TEST_F(CheckConfigFiles, AListenAddressMustBeNumeric) {
    const ToolRun r = check("plc: {listen_address: \"localhost:1502\"}\n", "--no-files");
    EXPECT_EQ(r.exitCode, 78);
    EXPECT_NE(r.err.find("plc.listen_address: 'localhost' is not a numeric IPv4 or IPv6 address"),
              std::string::npos)
        << r.err;
}

TEST_F(CheckConfigFiles, APrivilegedPortNeedsTheLowPortDropIn) {
    const std::string units = dir_ + "/hotgauged.service.d";
    fs::create_directories(units);
    fs::remove(units + "/low-port.conf");
    const std::string yaml = "plc: {listen_address: \"0.0.0.0:502\"}\n";
    // No drop-in: the unit cannot bind port 502; the message says which drop-in to install.
    ToolRun r = check(yaml, "--unit-dir " + quote(units));
    EXPECT_EQ(r.exitCode, 78);
    EXPECT_NE(r.err.find("plc.listen_address: port 502 is below 1024"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("low-port.conf"), std::string::npos) << r.err;
    // The shipped drop-in installed: ok.
    fs::copy_file(testsupport::kSourceDir + "/systemd/low-port.conf.example", units + "/low-port.conf");
    r = check(yaml, "--unit-dir " + quote(units));
    EXPECT_EQ(r.exitCode, 0) << r.err;
    // Away from the machine: a note, not a failure.
    fs::remove(units + "/low-port.conf");
    r = check(yaml, "--no-files --unit-dir " + quote(units));
    EXPECT_EQ(r.exitCode, 0) << r.err;
    EXPECT_NE(r.err.find("plc.listen_address: note: port 502 is below 1024"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace hotgauge
