// `hotgauge calibrate` end to end: a rendered shots folder through the real binary, and its errors.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "config/calibration_file.h"
#include "config/config.h"
#include "core/synth/scene.h"
#include "io/recording.h"
#include "tests/support/station.h"
#include "tests/support/tool_run.h"

namespace hotgauge {
namespace {

namespace fs = std::filesystem;

// The scene the shared station rendered the calibration shots of (tests/support/station.h): its
// `synthetic` section at the 1352x760 the station renders at. Truth for the tests below.
SceneSpec smallScene() {
    const config::ConfigResult loaded =
        config::loadConfigFile(testsupport::station() + "/turned_board/scene.yaml");
    EXPECT_TRUE(loaded.ok()) << loaded.error;
    SceneSpec spec = loaded.ok() ? loaded.config->synthetic : SceneSpec{};
    synth::resizeCameras(spec, 1352, 760);
    return spec;
}

using testsupport::readText;
using testsupport::ToolRun;

// The plant heights the station's boards were rendered at (the default station's).
const std::string kHeights = " --low-height-mm 0 --high-height-mm 500";

ToolRun runCalibrate(const std::string& args) { return testsupport::runTool("calibrate " + args); }

// A config's `cameras` section giving both cameras' true intrinsics: no intrinsics shots needed
// (and none of their slow calibration).
std::string trueIntrinsicsYaml(const SceneSpec& spec) {
    std::ostringstream cfg;
    cfg << "cameras:\n";
    for (Side side : {Side::Left, Side::Right}) {
        const Intrinsics t = synth::trueCamera(spec, side).intrinsics;
        cfg << "  " << sideName(side) << ":\n    width_px: 1352\n    height_px: 760\n    intrinsics:\n"
            << "      fx_px: " << t.fxPx << "\n      fy_px: " << t.fyPx << "\n      cx_px: " << t.cxPx
            << "\n      cy_px: " << t.cyPx << "\n      k1: " << t.k1 << "\n      k2: " << t.k2
            << "\n      p1: " << t.p1 << "\n      p2: " << t.p2 << "\n      k3: " << t.k3 << "\n";
    }
    return cfg.str();
}

class CalibrateTool : public ::testing::Test {
  protected:
    // One shots folder for the whole suite (per process), copied from the shared station.
    static void SetUpTestSuite() {
        root_ = new std::string(testsupport::freshTempDir("calibrate_tool"));
        // The station's shots of off-centre principal points and a turned board, and a view
        // without a board: rejected and reported, not fatal.
        ASSERT_TRUE(testsupport::copyFromStation("turned_board/shots", *root_ + "/shots"));
        ASSERT_EQ(io::writeImage(io::shotsIntrinsicsDir(*root_ + "/shots", Side::Left) + "/999999.png",
                                 cv::Mat(760, 1352, CV_8UC1, cv::Scalar(90))),
                  "");
    }
    static void TearDownTestSuite() {
        fs::remove_all(*root_);
        delete root_;
        root_ = nullptr;
    }

    void SetUp() override {
        dir_ = *root_ + "/" + testsupport::currentTestName();
        fs::create_directories(dir_);
    }

    // A private copy of the shots folder to damage.
    std::string copyShots() {
        const std::string to = dir_ + "/shots";
        fs::copy(*root_ + "/shots", to, fs::copy_options::recursive);
        return to;
    }

    static std::string shots() { return *root_ + "/shots"; }

    static std::string* root_;
    std::string dir_;
};

std::string* CalibrateTool::root_ = nullptr;

TEST_F(CalibrateTool, CalibratesRenderedShotsAndWritesAValidFile) {
    const std::string out = dir_ + "/cal.yaml";
    const ToolRun r = runCalibrate("--shots '" + shots() + "' --out '" + out +
                                   "' --low-height-mm 800 --high-height-mm 1300");
    ASSERT_EQ(r.exitCode, 0) << r.err << r.out;
    EXPECT_NE(r.out.find("reprojection RMS"), std::string::npos) << r.out;
    EXPECT_NE(
        r.out.find("rejected intrinsics/left/999999.png: checkerboard of 9 x 6 inner corners not found"),
        std::string::npos)
        << r.out;
    EXPECT_NE(r.err.find("left intrinsics 1/15"), std::string::npos) << "progress on stderr: " << r.err;
    EXPECT_EQ(r.err.find("WARNING"), std::string::npos) << r.err;
    // Where the station can measure: a heading and a line per 15 degrees from 0 to 180, for the
    // default 190 mm bar midway between the boards (500 mm apart) against the default limit.
    EXPECT_NE(r.out.find("where this station can measure: expected 1-sigma of a 190.0 mm bar 250 mm above "
                         "the low board by its direction from the board's x axis (limit 0.250 mm"),
              std::string::npos)
        << r.out;
    for (int deg = 0; deg <= 180; deg += 15)
        EXPECT_NE(r.out.find("\n  " +
                             std::string(deg < 10    ? "    "
                                         : deg < 100 ? "   "
                                                     : "  ") +
                             std::to_string(deg) + " deg  "),
                  std::string::npos)
            << deg << ":\n"
            << r.out;
    EXPECT_NE(r.out.find(" 90 deg        0.0"), std::string::npos) << "across the baseline:\n" << r.out;

    const config::CalibrationResult cr = config::loadCalibrationFile(out);
    ASSERT_TRUE(cr.ok()) << cr.error;
    const calib::StationCalibration& cal = *cr.calibration;
    const SceneSpec spec = smallScene();
    const Pose lowToSynth = synth::trueBoardToWorld(spec, false);
    for (Side s : {Side::Left, Side::Right}) {
        const CameraModel truth = synth::trueCamera(spec, s);
        const Intrinsics& g = cal.camera(s).intrinsics;
        EXPECT_NEAR(g.fxPx / truth.intrinsics.fxPx, 1.0, 0.003);
        EXPECT_NEAR(g.cxPx / truth.intrinsics.cxPx, 1.0, 0.003);
        EXPECT_LE(cal.camera(s).intrinsicsRmsPx, 0.2);
        EXPECT_EQ(cal.camera(s).intrinsicsSource, "shots");
        const cv::Vec3d want =
            calib::lowBoardToWorld().toCamera(lowToSynth.inverse().toCamera(truth.centreWorld()));
        EXPECT_LT(cv::norm(cal.camera(s).centreWorldMm() - want), 8.0) << sideName(s);
        EXPECT_EQ(cal.camera(s).low.image, std::string("boards/low/") + sideName(s) + ".png");
    }
    EXPECT_EQ(cal.camera(Side::Left).viewsRejected.size(), 1u);
    EXPECT_NEAR(cal.highBoardHeightMm, 500.0, 1.0);
    EXPECT_EQ(*cal.givenLowHeightMm, 800.0);
    EXPECT_EQ(cal.toolVersion, "hotgauge 0.1.0");
}

TEST_F(CalibrateTool, RefusesASeparationThatDisagreesUnlessAccepted) {
    const std::string out = dir_ + "/cal.yaml";
    std::ofstream(out) << "previous calibration\n";
    const std::string args =
        "--shots '" + shots() + "' --out '" + out + "' --low-height-mm 0 --high-height-mm 520";
    const ToolRun r = runCalibrate(args);
    EXPECT_EQ(r.exitCode, 65) << r.err;
    EXPECT_NE(r.err.find("the measured low->high board separation 500."), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("--accept-height-mismatch"), std::string::npos) << r.err;
    EXPECT_EQ(readText(out), "previous calibration\n");  // nothing written

    const ToolRun accepted = runCalibrate(args + " --accept-height-mismatch");
    ASSERT_EQ(accepted.exitCode, 0) << accepted.err;
    EXPECT_NE(accepted.err.find("WARNING: the measured low->high board separation"), std::string::npos)
        << accepted.err;
    const config::CalibrationResult cr = config::loadCalibrationFile(out);
    ASSERT_TRUE(cr.ok()) << cr.error;
    EXPECT_EQ(cr.calibration->warnings.size(), 1u);
}

// 8 typed for 80: every distance the fit finds is ten times too small, so the 500 mm separation
// comes out 50 mm and a 190 mm bar would measure 19 mm. The given heights catch it.
TEST_F(CalibrateTool, AWrongSquareSizeIsRefusedAndTheRightOneNamed) {
    const std::string out = dir_ + "/cal.yaml";
    const ToolRun r = runCalibrate("--shots '" + shots() + "' --out '" + out + "' --square-mm 8" + kHeights);
    EXPECT_EQ(r.exitCode, 65) << r.err;
    EXPECT_NE(r.err.find("separation 50."), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("(8.00 mm given; the heights imply 80."), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out));
}

TEST_F(CalibrateTool, TheBoardHeightsAreRequired) {
    const std::string out = dir_ + "/cal.yaml";
    ToolRun r = runCalibrate("--shots '" + shots() + "' --out '" + out + "'");
    EXPECT_EQ(r.exitCode, 64) << r.err;
    EXPECT_NE(r.err.find("the plant heights of the board surfaces are required"), std::string::npos) << r.err;
    r = runCalibrate("--shots '" + shots() + "' --out '" + out + "' --low-height-mm 0");
    EXPECT_EQ(r.exitCode, 64) << r.err;
    EXPECT_FALSE(fs::exists(out));
}

TEST_F(CalibrateTool, ChecksTheCamerasAgainstTheGivenCameraHeight) {
    // The cameras' true heights above the low board (the plant datum is the low board, 0 mm).
    const SceneSpec spec = smallScene();
    const Pose lowToSynth = synth::trueBoardToWorld(spec, false);
    double trueZ[2];
    for (Side s : {Side::Left, Side::Right}) {
        const cv::Vec3d c = calib::lowBoardToWorld().toCamera(
            lowToSynth.inverse().toCamera(synth::trueCamera(spec, s).centreWorld()));
        trueZ[sideIndex(s)] = c[2];
    }
    const double mean = 0.5 * (trueZ[0] + trueZ[1]);
    ASSERT_LT(std::abs(trueZ[0] - trueZ[1]), 20.0);  // one height fits both within the tolerance
    const std::string out = dir_ + "/cal.yaml";
    const std::string base = "--shots '" + shots() + "' --out '" + out + "'" + kHeights;
    ToolRun r = runCalibrate(base + " --camera-height-mm " + std::to_string(mean));
    ASSERT_EQ(r.exitCode, 0) << r.err;
    fs::remove(out);

    // Through the config's station.camera_height_mm, 400 mm off.
    std::ofstream(dir_ + "/station.yaml")
        << "version: 1\nstation:\n  camera_height_mm: " << mean + 400 << "\n";
    r = runCalibrate("--shots '" + shots() + "' --out '" + out + "' --config '" + dir_ + "/station.yaml'");
    EXPECT_EQ(r.exitCode, 65) << r.err;
    EXPECT_NE(r.err.find("the left camera comes out"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("check the camera height"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out));
}

TEST_F(CalibrateTool, IntrinsicsFromTheConfigMakeIntrinsicsShotsOptional) {
    const std::string s = copyShots();
    fs::remove_all(s + "/intrinsics");
    const SceneSpec spec = smallScene();
    std::ofstream(dir_ + "/station.yaml") << "version: 1\nstation:\n  low_board_height_mm: 100\n  "
                                             "high_board_height_mm: 600\n"
                                          << trueIntrinsicsYaml(spec);
    const std::string out = dir_ + "/cal.yaml";
    const ToolRun r =
        runCalibrate("--shots '" + s + "' --out '" + out + "' --config '" + dir_ + "/station.yaml'");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const config::CalibrationResult cr = config::loadCalibrationFile(out);
    ASSERT_TRUE(cr.ok()) << cr.error;
    EXPECT_EQ(cr.calibration->camera(Side::Right).intrinsicsSource, "config");
    EXPECT_EQ(*cr.calibration->givenHighHeightMm, 600.0);
    EXPECT_NEAR(cr.calibration->highBoardHeightMm, 500.0, 1.0);
    EXPECT_TRUE(cr.calibration->warnings.empty()) << cr.calibration->warnings[0];

    // The same config with another image size: the board shots do not match it.
    std::string text = readText(dir_ + "/station.yaml");
    text.replace(text.find("width_px: 1352"), 14, "width_px: 1600");
    std::ofstream(dir_ + "/other.yaml") << text;
    const ToolRun bad =
        runCalibrate("--shots '" + s + "' --out '" + out + ".2' --config '" + dir_ + "/other.yaml'");
    EXPECT_EQ(bad.exitCode, 65) << bad.err;
    EXPECT_NE(bad.err.find("boards/low/left.png: image is 1352 x 760 px"), std::string::npos) << bad.err;
    EXPECT_FALSE(fs::exists(out + ".2"));

    // Only board shots, the board's squares given: said at the first, which ends the calibration
    // anyway (the board lies 5 m away: its squares are too small for the quick look at reduced scale).
    const ToolRun squares = runCalibrate("--shots '" + s + "' --out '" + out + ".3' --config '" + dir_ +
                                         "/station.yaml' --board 10x7");
    EXPECT_EQ(squares.exitCode, 1) << squares.err;
    EXPECT_NE(
        squares.err.find("boards/low/left.png: no checkerboard of 10x7 inner corners, but one of 9x6 is "
                         "there: did you mean 9x6 (inner corners)?"),
        std::string::npos)
        << squares.err;
    EXPECT_FALSE(fs::exists(out + ".3"));
}

// station.bar_direction_deg: a warning on stderr and in the file where the diameter's expected
// sigma is above measurement.max_diameter_sigma_mm or half of it, none where it is well below.
TEST_F(CalibrateTool, WarnsWhenTheBarDirectionIsPoorlyConditioned) {
    const SceneSpec spec = smallScene();
    // The baseline's direction in the calibrated world (the board is turned on this station).
    const Pose toCal = calib::lowBoardToWorld().compose(synth::trueBoardToWorld(spec, false).inverse());
    const cv::Vec3d b = toCal.toCamera(synth::trueCamera(spec, Side::Right).centreWorld()) -
                        toCal.toCamera(synth::trueCamera(spec, Side::Left).centreWorld());
    const double baselineDeg = std::fmod(std::atan2(b[1], b[0]) * 180.0 / M_PI + 360.0, 180.0);
    const std::string s = copyShots();
    fs::remove_all(s + "/intrinsics");
    int run = 0;
    auto calibrateWith = [&](const std::string& extra, config::CalibrationResult& file) {
        const std::string cfg = dir_ + "/station" + std::to_string(run) + ".yaml";
        const std::string out = dir_ + "/cal" + std::to_string(run++) + ".yaml";
        std::ofstream(cfg) << "version: 1\n" << trueIntrinsicsYaml(spec) << extra;
        const ToolRun r = runCalibrate("--shots '" + s + "' --out '" + out + "' --config '" + cfg + "'");
        EXPECT_EQ(r.exitCode, 0) << r.err;
        file = config::loadCalibrationFile(out);
        EXPECT_TRUE(file.ok()) << file.error;
        return r;
    };
    char along[160];
    std::snprintf(along, sizeof along, "station:\n  bar_direction_deg: %.2f\n", baselineDeg);
    config::CalibrationResult file;
    ToolRun r = calibrateWith(along, file);
    EXPECT_NE(r.err.find("WARNING: station.bar_direction_deg "), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(": the station cannot measure a bar in that direction"), std::string::npos) << r.err;
    ASSERT_TRUE(file.ok());
    ASSERT_EQ(file.calibration->warnings.size(), 1u);
    EXPECT_EQ(file.calibration->warnings[0].rfind("station.bar_direction_deg ", 0), 0u)
        << file.calibration->warnings[0];

    // Across the baseline: well below the limit, no warning.
    const std::string across =
        "station:\n  bar_direction_deg: " + std::to_string(std::fmod(baselineDeg + 90, 180)) + "\n";
    r = calibrateWith(across, file);
    EXPECT_EQ(r.err.find("WARNING"), std::string::npos) << r.err;
    ASSERT_TRUE(file.ok());
    EXPECT_TRUE(file.calibration->warnings.empty());

    // The same direction with a limit of 0.1 mm: its ~0.07 mm is above half of it.
    r = calibrateWith(across + "measurement:\n  max_diameter_sigma_mm: 0.1\n", file);
    EXPECT_NE(r.err.find("above half of measurement.max_diameter_sigma_mm (0.100 mm)"), std::string::npos)
        << r.err;
    EXPECT_NE(r.out.find("  marginal\n"), std::string::npos) << r.out;
    ASSERT_TRUE(file.ok());
    EXPECT_EQ(file.calibration->warnings.size(), 1u);
}

TEST_F(CalibrateTool, MissingBoardShotIsNamed) {
    const std::string s = copyShots();
    fs::remove(io::shotsBoardPath(s, true, Side::Right));
    const ToolRun r = runCalibrate("--shots '" + s + "' --out '" + dir_ + "/cal.yaml'" + kHeights);
    EXPECT_EQ(r.exitCode, 66);
    EXPECT_NE(r.err.find(io::shotsBoardPath(s, true, Side::Right) + ": missing"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir_ + "/cal.yaml"));
}

// Board shots in another format the docs list (TIFF and BMP: lossless, so the result is the same).
TEST_F(CalibrateTool, BoardShotsInOtherListedFormatsCalibrate) {
    const std::string s = copyShots();
    for (bool high : {false, true}) {
        const std::string png = io::shotsBoardPath(s, high, Side::Right);
        cv::Mat img;
        ASSERT_EQ(io::readImage(png, img), "");
        const std::string other = png.substr(0, png.size() - 4) + (high ? ".bmp" : ".tif");
        ASSERT_EQ(io::writeImage(other, img), "");
        fs::remove(png);
    }
    const std::string out = dir_ + "/formats.yaml";
    const ToolRun r =
        runCalibrate("--shots '" + s + "' --out '" + out + "' --low-height-mm 800 --high-height-mm 1300");
    EXPECT_EQ(r.exitCode, 0) << r.err;
    EXPECT_TRUE(fs::exists(out));
}

TEST_F(CalibrateTool, BlankBoardShotIsNamedAndNothingIsWritten) {
    const std::string s = copyShots();
    const std::string blank = io::shotsBoardPath(s, false, Side::Right);
    ASSERT_EQ(io::writeImage(blank, cv::Mat(760, 1352, CV_8UC1, cv::Scalar(200))), "");
    const std::string out = dir_ + "/cal.yaml";
    std::ofstream(out) << "previous calibration\n";
    const ToolRun r = runCalibrate("--shots '" + s + "' --out '" + out + "'" + kHeights);
    EXPECT_EQ(r.exitCode, 1);
    EXPECT_NE(r.err.find(blank + ": checkerboard of 9 x 6 inner corners not found"), std::string::npos)
        << r.err;
    EXPECT_EQ(readText(out), "previous calibration\n");  // untouched
}

TEST_F(CalibrateTool, TooFewViewsStatesTheMinimum) {
    const std::string s = copyShots();
    const std::vector<std::string> views = io::listImages(io::shotsIntrinsicsDir(s, Side::Right));
    for (size_t i = 4; i < views.size(); ++i) fs::remove(views[i]);
    const ToolRun r = runCalibrate("--shots '" + s + "' --out '" + dir_ + "/cal.yaml'" + kHeights);
    EXPECT_EQ(r.exitCode, 1);
    EXPECT_NE(r.err.find("right camera: too few views for the intrinsics: 4"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("at least 5"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir_ + "/cal.yaml"));
}

TEST_F(CalibrateTool, MismatchedImageSizeIsNamed) {
    const std::string s = copyShots();
    const std::string victim = io::listImages(io::shotsIntrinsicsDir(s, Side::Left))[3];
    cv::Mat img;
    ASSERT_EQ(io::readImage(victim, img), "");
    cv::resize(img, img, cv::Size(1280, 720));
    ASSERT_EQ(io::writeImage(victim, img), "");
    const ToolRun r = runCalibrate("--shots '" + s + "' --out '" + dir_ + "/cal.yaml'" + kHeights);
    EXPECT_EQ(r.exitCode, 65);
    EXPECT_NE(r.err.find(victim + ": image is 1280 x 720 px"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir_ + "/cal.yaml"));
}

// 10x7 is the squares of the station's board (9 x 6 inner corners): said at the second shot that
// shows it, not after searching every shot for a board that is not there.
TEST_F(CalibrateTool, SquaresGivenForInnerCornersAreNamedAtTheFirstShots) {
    const std::string out = dir_ + "/cal.yaml";
    const ToolRun r = runCalibrate("--shots '" + shots() + "' --out '" + out + "' --board 10x7" + kHeights);
    EXPECT_EQ(r.exitCode, 1) << r.err;
    EXPECT_NE(r.err.find("intrinsics/left/"), std::string::npos) << r.err;  // the shot is named
    EXPECT_NE(
        r.err.find("no checkerboard of 10x7 inner corners, but one of 9x6 is there: did you mean 9x6 (inner "
                   "corners)?"),
        std::string::npos)
        << r.err;
    EXPECT_EQ(r.err.find("left intrinsics 3/"), std::string::npos)
        << "went on past the second shot: " << r.err;
    EXPECT_FALSE(fs::exists(out));
}

TEST_F(CalibrateTool, CommandLineConfigAndOutputErrors) {
    ToolRun r = runCalibrate("--out x.yaml");
    EXPECT_EQ(r.exitCode, 64);
    EXPECT_NE(r.err.find("--shots DIR is required"), std::string::npos) << r.err;
    r = runCalibrate("--shots a --out b --frobnicate 1");
    EXPECT_EQ(r.exitCode, 64);
    r = runCalibrate("--shots a --out b --board 9by6");
    EXPECT_EQ(r.exitCode, 64);
    r = runCalibrate("--shots '" + dir_ + "/nowhere' --out '" + dir_ + "/cal.yaml'" + kHeights);
    EXPECT_EQ(r.exitCode, 66);
    EXPECT_NE(r.err.find("nowhere: no such shots folder"), std::string::npos) << r.err;
    std::ofstream(dir_ + "/broken.yaml") << "version: 1\nstation: [\n";
    r = runCalibrate("--shots '" + shots() + "' --out '" + dir_ + "/cal.yaml' --config '" + dir_ +
                     "/broken.yaml'");
    EXPECT_EQ(r.exitCode, 78);
    EXPECT_NE(r.err.find("broken.yaml"), std::string::npos) << r.err;
    r = runCalibrate("--shots '" + shots() + "' --out '" + dir_ + "/no/such/dir/cal.yaml'" + kHeights);
    EXPECT_EQ(r.exitCode, 73) << r.err;
    EXPECT_NE(r.err.find("no/such/dir/cal.yaml"), std::string::npos) << r.err;
    r = runCalibrate("--help");
    EXPECT_EQ(r.exitCode, 0);
    EXPECT_NE(r.out.find("--low-height-mm"), std::string::npos);
}

}  // namespace
}  // namespace hotgauge
