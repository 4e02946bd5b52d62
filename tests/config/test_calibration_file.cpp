// Calibration file: exact round trip, and every kind of damage refused with the file and field named.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <regex>

#include "config/calibration_file.h"
#include "tests/core/calibration_test_util.h"

namespace hotgauge {
namespace {

calib::StationCalibration sampleCalibration() {
    const BoardSpec board;
    const CameraModel cams[2] = {calibtest::stationCamera(false), calibtest::stationCamera(true)};
    const Pose low = calibtest::boardLyingAt(0.0, 10.0, {0, 0, 0}, board);
    const Pose high = calibtest::boardLyingAt(500.0, 12.0, {40, 0, 0}, board);
    calib::StationInput in;
    in.board = board;
    in.givenLowHeightMm = 812.5;
    in.givenHighHeightMm = 1312.5;
    for (int s = 0; s < 2; ++s) {
        in.intrinsics[static_cast<size_t>(s)] = cams[s].intrinsics;
        in.low[static_cast<size_t>(s)] = {
            "boards/low/" + std::string(s ? "right" : "left") + ".png",
            calibtest::projectBoard(cams[s], low, board, 0.05, 1 + static_cast<unsigned>(s))};
        in.high[static_cast<size_t>(s)] = {
            "boards/high/" + std::string(s ? "right" : "left") + ".png",
            calibtest::projectBoard(cams[s], high, board, 0.05, 5 + static_cast<unsigned>(s))};
    }
    calib::StationResult r = calib::calibrateStation(in);
    EXPECT_TRUE(r.ok) << r.error;
    calib::StationCalibration cal = r.calibration;
    cal.createdUtc = "2024-05-01T12:00:00Z";
    cal.toolVersion = "hotgauge 0.1.0";
    cal.warnings.push_back("a \"quoted\" warning");
    for (calib::CameraCalibration& c : cal.cameras) {
        c.intrinsicsSource = "shots";
        c.intrinsicsRmsPx = 0.0731;
        c.k3Fixed = true;
        c.viewsUsed = {"intrinsics/left/000000.png", "intrinsics/left/000001.png"};
        c.viewsRejected = {{"intrinsics/left/000002.png", "board not found"}};
    }
    return cal;
}

void expectPoseEq(const Pose& a, const Pose& b) {
    for (int i = 0; i < 9; ++i) EXPECT_EQ(a.R.val[i], b.R.val[i]);
    for (int i = 0; i < 3; ++i) EXPECT_EQ(a.t[i], b.t[i]);
}

TEST(CalibrationFile, RoundTripIsExact) {
    const calib::StationCalibration cal = sampleCalibration();
    const std::string text = config::renderCalibrationYaml(cal);
    const config::CalibrationResult r = config::loadCalibrationString(text, "cal.yaml");
    ASSERT_TRUE(r.ok()) << r.error << "\n" << text;
    const calib::StationCalibration& got = *r.calibration;
    EXPECT_EQ(got.board.innerCornersX, 9);
    EXPECT_EQ(got.board.innerCornersY, 6);
    EXPECT_EQ(got.board.squareMm, 80.0);
    EXPECT_EQ(got.createdUtc, cal.createdUtc);
    EXPECT_EQ(got.toolVersion, cal.toolVersion);
    EXPECT_EQ(got.warnings, cal.warnings);
    ASSERT_TRUE(got.givenLowHeightMm && got.givenHighHeightMm);
    EXPECT_EQ(*got.givenLowHeightMm, 812.5);
    EXPECT_EQ(*got.givenHighHeightMm, 1312.5);
    EXPECT_EQ(got.highBoardHeightMm, cal.highBoardHeightMm);
    EXPECT_EQ(got.highBoardTiltDeg, cal.highBoardTiltDeg);
    EXPECT_EQ(got.highLeftRightMaxMm, cal.highLeftRightMaxMm);
    EXPECT_EQ(got.highLeftRightHeightMm, cal.highLeftRightHeightMm);
    EXPECT_EQ(got.stationRmsPx, cal.stationRmsPx);
    expectPoseEq(got.highBoardToWorld, cal.highBoardToWorld);
    for (Side s : {Side::Left, Side::Right}) {
        const calib::CameraCalibration &a = got.camera(s), &b = cal.camera(s);
        EXPECT_EQ(a.intrinsics.fxPx, b.intrinsics.fxPx);
        EXPECT_EQ(a.intrinsics.fyPx, b.intrinsics.fyPx);
        EXPECT_EQ(a.intrinsics.cxPx, b.intrinsics.cxPx);
        EXPECT_EQ(a.intrinsics.cyPx, b.intrinsics.cyPx);
        EXPECT_EQ(a.intrinsics.k1, b.intrinsics.k1);
        EXPECT_EQ(a.intrinsics.k2, b.intrinsics.k2);
        EXPECT_EQ(a.intrinsics.p1, b.intrinsics.p1);
        EXPECT_EQ(a.intrinsics.p2, b.intrinsics.p2);
        EXPECT_EQ(a.intrinsics.k3, b.intrinsics.k3);
        EXPECT_EQ(a.intrinsics.imageSize, b.intrinsics.imageSize);
        EXPECT_EQ(a.intrinsicsSource, b.intrinsicsSource);
        EXPECT_EQ(a.intrinsicsRmsPx, b.intrinsicsRmsPx);
        EXPECT_EQ(a.k3Fixed, b.k3Fixed);
        EXPECT_EQ(a.viewsUsed, b.viewsUsed);
        ASSERT_EQ(a.viewsRejected.size(), 1u);
        EXPECT_EQ(a.viewsRejected[0].name, b.viewsRejected[0].name);
        EXPECT_EQ(a.viewsRejected[0].reason, b.viewsRejected[0].reason);
        expectPoseEq(a.worldToCamera, b.worldToCamera);
        for (bool high : {false, true}) {
            const calib::CameraBoardView& va = high ? a.high : a.low;
            const calib::CameraBoardView& vb = high ? b.high : b.low;
            EXPECT_EQ(va.image, vb.image);
            EXPECT_EQ(va.rmsPx, vb.rmsPx);
            expectPoseEq(va.boardToCamera, vb.boardToCamera);
            EXPECT_EQ(va.cornersPx, vb.cornersPx);
            EXPECT_EQ(va.cornersUndistortedPx, vb.cornersUndistortedPx);
        }
    }
    // Rendering the loaded calibration again gives the same text.
    EXPECT_EQ(config::renderCalibrationYaml(got), text);
}

TEST(CalibrationFile, ReadsFromDiskAndNamesAMissingFile) {
    const std::string path = ::testing::TempDir() + "/hotgauge_calibration_roundtrip.yaml";
    {
        std::ofstream f(path);
        f << config::renderCalibrationYaml(sampleCalibration());
    }
    const config::CalibrationResult ok = config::loadCalibrationFile(path);
    EXPECT_TRUE(ok.ok()) << ok.error;
    std::remove(path.c_str());
    const config::CalibrationResult missing = config::loadCalibrationFile(path);
    EXPECT_FALSE(missing.ok());
    EXPECT_EQ(missing.calibration, nullptr);
    EXPECT_NE(missing.error.find(path), std::string::npos) << missing.error;
}

struct Damage {
    const char* what;
    std::string pattern;      // regex on the rendered text
    std::string replacement;  // first match replaced
    std::string field;        // expected in the error
};

void PrintTo(const Damage& d, std::ostream* os) { *os << d.what; }

class CalibrationFileDamage : public ::testing::TestWithParam<Damage> {};

TEST_P(CalibrationFileDamage, IsRefusedNamingFileAndField) {
    const Damage& d = GetParam();
    const std::string text = config::renderCalibrationYaml(sampleCalibration());
    const std::string bad = std::regex_replace(text, std::regex(d.pattern), d.replacement,
                                               std::regex_constants::format_first_only);
    ASSERT_NE(bad, text) << "the damage pattern did not match: " << d.pattern;
    const config::CalibrationResult r = config::loadCalibrationString(bad, "station.yaml");
    EXPECT_FALSE(r.ok()) << d.what;
    EXPECT_EQ(r.calibration, nullptr);
    EXPECT_EQ(r.error.rfind("station.yaml:", 0), 0u) << r.error;
    EXPECT_NE(r.error.find(d.field), std::string::npos) << d.what << ": " << r.error;
}

INSTANTIATE_TEST_SUITE_P(
    Fields, CalibrationFileDamage,
    ::testing::Values(
        Damage{"wrong format", "format: hotgauge-calibration", "format: something-else", "format"},
        Damage{"newer version", "version: 1", "version: 2", "unsupported version 2"},
        Damage{"missing field", "  square_mm: 80\n", "", "board.square_mm: missing"},
        Damage{"unknown key", "  margin_mm: 60\n", "  margin_mm: 60\n  colour: red\n",
               "board.colour: unknown key"},
        Damage{"NaN", "height_mm: [-0-9.e]+", "height_mm: .nan", "high_board.height_mm: not finite"},
        Damage{"not a number", "station_rms_px: [-0-9.e]+", "station_rms_px: fast", "station_rms_px"},
        Damage{"negative focal", "camera_matrix_px: \\[\\[", "camera_matrix_px: [[-", "focal lengths"},
        Damage{"short matrix row", "camera_matrix_px: \\[\\[([-0-9.e]+), 0, ", "camera_matrix_px: [[$1, ",
               "cameras.left.intrinsics.camera_matrix_px[0]"},
        Damage{"4 distortion coefficients", "distortion: \\[[-0-9.e]+, ", "distortion: [",
               "cameras.left.intrinsics.distortion: expected a sequence of 5"},
        Damage{"translation of 2", "translation_mm: \\[[-0-9.e]+, ", "translation_mm: [",
               "high_board.board_to_world.translation_mm"},
        Damage{"not a rotation", "rotation: \\[\\[[-0-9.e]+,", "rotation: [[0.5,", "not a rotation"},
        Damage{"corner missing", "(corners_px:\n\\s+- \\[)\\[[-0-9.e]+, [-0-9.e]+\\], ", "$1",
               "cameras.left.boards.low.corners_px[0]: expected 9 corners, got 8"},
        Damage{"row missing", "(corners_undistorted_px:\n)\\s+- [^\n]+\n", "$1",
               "corners_undistorted_px: expected 6 rows"},
        Damage{"board changed", "inner_corners_x: 9", "inner_corners_x: 8", "expected 8 corners"},
        Damage{"centre edited", "centre_world_mm: \\[[-0-9.e]+", "centre_world_mm: [123.5",
               "centre_world_mm: does not match"},
        Damage{"zero width", "image_width_px: [0-9]+", "image_width_px: 0",
               "image_width_px: must be positive"},
        Damage{"duplicate key", "  square_mm: 80\n", "  square_mm: 80\n  square_mm: 81\n", "duplicate key"}));

TEST(CalibrationFile, NotYamlOrNotACalibration) {
    config::CalibrationResult r = config::loadCalibrationString("a: [1, 2", "x.yaml");
    EXPECT_FALSE(r.ok());
    EXPECT_NE(r.error.find("x.yaml:"), std::string::npos) << r.error;
    r = config::loadCalibrationString("- 1\n- 2\n", "x.yaml");
    EXPECT_FALSE(r.ok());
    EXPECT_NE(r.error.find("calibration"), std::string::npos) << r.error;
    r = config::loadCalibrationString("format: hotgauge-calibration\nversion: 1\n", "x.yaml");
    EXPECT_FALSE(r.ok());
    EXPECT_NE(r.error.find("created_utc: missing"), std::string::npos) << r.error;
}

}  // namespace
}  // namespace hotgauge
