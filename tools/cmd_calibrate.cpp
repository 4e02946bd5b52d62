// `hotgauge calibrate`: intrinsics and the low/high board poses from a shots folder -> calibration file.
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "common/args.h"
#include "config/calibration_file.h"
#include "config/config.h"
#include "core/calibration.h"
#include "core/calibration_shots.h"
#include "io/atomic_file.h"
#include "io/recording.h"
#include "tools/commands.h"

namespace hotgauge::tools {
namespace {

namespace fs = std::filesystem;

constexpr const char* kToolVersion = "hotgauge " HOTGAUGE_VERSION;

struct Options {
    std::string shotsDir, outPath, configPath;
    std::optional<BoardSpec> boardSize;  // only innerCorners set
    std::optional<double> squareMm, lowMm, highMm, cameraMm;
    double toleranceMm = 3.0;
    double cameraToleranceMm = 50.0;
    bool acceptHeightMismatch = false;
};

// Returns -1 when parsed, else an exit code (after printing the reason).
int parseArgs(const std::vector<std::string>& args, Options& o) {
    int boardX = 0, boardY = 0;
    double squareMm = 0, lowMm = 0, highMm = 0, cameraMm = 0;
    ArgParser ap(
        "calibrate", "calibrate --shots DIR --out FILE [options]",
        "Calibrates both cameras and the low/high board positions from a shots folder:\n"
        "  DIR/intrinsics/{left,right}/*.png   hand-held board views (optional when the\n"
        "                                      config gives a camera's intrinsics)\n"
        "  DIR/boards/{low,high}/{left,right}.png   the board lying at the two heights\n"
        "Images may be .png, .jpg/.jpeg, .tif/.tiff, .bmp or .pgm (docs/formats.md).",
        "The plant heights of the two board surfaces are required (--low-height-mm and --high-height-mm,\n"
        "or the config's station section): a measured separation that disagrees with them, as a wrong\n"
        "--square-mm makes it, is an error and nothing is written.\n"
        "exit codes: 0 ok, 1 calibration failed (board not found or of another size, too few views),\n"
        "64 bad command line, 65 bad images or the fit disagrees with the given heights, 66 missing\n"
        "shots, 73 cannot write FILE, 78 bad config");
    ap.text("--shots", "DIR", &o.shotsDir, "the shots folder", true);
    ap.text("--out", "FILE", &o.outPath, "the calibration file to write (atomically)", true);
    ap.text("--config", "FILE", &o.configPath,
            "take the board, the heights and any camera intrinsics from it");
    ap.size("--board", "WxH", &boardX, &boardY,
            "inner corners of the board, not squares: 10x7 squares are 9x6 (default 9x6, or the config's)", 3,
            100);
    ap.number("--square-mm", "S", &squareMm, "square size in mm (default 80, or the config's)");
    ap.number("--low-height-mm", "H", &lowMm,
              "plant height of the low board surface (required, or the config's)");
    ap.number("--high-height-mm", "H", &highMm,
              "plant height of the high board surface (required, or the config's)");
    ap.number("--separation-tolerance-mm", "T", &o.toleranceMm,
              "the measured low->high separation may differ from the given one by T (default 3)");
    ap.number(
        "--camera-height-mm", "H", &cameraMm,
        "plant height of the cameras' optical centres, checked (default: the config's camera_height_mm)");
    ap.number("--camera-height-tolerance-mm", "T", &o.cameraToleranceMm,
              "the cameras' measured heights may differ from the given one by T (default 50)");
    ap.flag("--accept-height-mismatch", &o.acceptHeightMismatch,
            "write the calibration although it disagrees with the given heights (a warning in the file)");
    if (const int rc = ap.parse(args); rc >= 0) return rc;
    if (ap.given("--board")) {
        BoardSpec b;
        b.innerCornersX = boardX;
        b.innerCornersY = boardY;
        o.boardSize = b;
    }
    if (ap.given("--square-mm")) {
        if (!(squareMm > 0)) return ap.fail(kExitUsage, "--square-mm wants a positive number");
        o.squareMm = squareMm;
    }
    if (ap.given("--low-height-mm")) o.lowMm = lowMm;
    if (ap.given("--high-height-mm")) o.highMm = highMm;
    if (ap.given("--camera-height-mm")) o.cameraMm = cameraMm;
    if (!(o.toleranceMm > 0)) return ap.fail(kExitUsage, "--separation-tolerance-mm wants a positive number");
    if (!(o.cameraToleranceMm > 0))
        return ap.fail(kExitUsage, "--camera-height-tolerance-mm wants a positive number");
    return -1;
}

std::string relativeTo(const std::string& path, const std::string& base) {
    std::error_code ec;
    const fs::path rel = fs::relative(path, base, ec);
    return ec || rel.empty() ? path : rel.generic_string();
}

std::string utcNow() {
    const std::time_t t = std::time(nullptr);
    std::tm tm{};
    gmtime_r(&t, &tm);
    char buf[32];
    std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
    return buf;
}

calib::ShotImage fileShot(const std::string& path, const std::string& shotsDir) {
    return {relativeTo(path, shotsDir), path, [path](cv::Mat& img) { return io::readImage(path, img); }};
}

void printSummary(const calib::StationCalibration& cal, const std::string& outPath) {
    std::printf("calibration written to %s\n", outPath.c_str());
    for (Side s : {Side::Left, Side::Right}) {
        const calib::CameraCalibration& c = cal.camera(s);
        const Intrinsics& in = c.intrinsics;
        std::printf("%s camera (%d x %d px), intrinsics from %s:\n", sideName(s), in.imageSize.width,
                    in.imageSize.height, c.intrinsicsSource.c_str());
        std::printf("  fx %.2f  fy %.2f  cx %.2f  cy %.2f px; k1 %.5f k2 %.5f p1 %.6f p2 %.6f k3 %.5f%s\n",
                    in.fxPx, in.fyPx, in.cxPx, in.cyPx, in.k1, in.k2, in.p1, in.p2, in.k3,
                    c.k3Fixed ? " (fixed)" : "");
        if (c.intrinsicsSource == "shots") {
            std::printf("  reprojection RMS %.3f px over %zu views\n", c.intrinsicsRmsPx, c.viewsUsed.size());
            for (const std::string& v : c.viewsUsed) std::printf("    used     %s\n", v.c_str());
            for (const calib::RejectedView& v : c.viewsRejected) {
                std::printf("    rejected %s: %s\n", v.name.c_str(), v.reason.c_str());
            }
        }
        const cv::Vec3d cw = c.centreWorldMm();
        std::printf("  centre in the world frame (%.1f, %.1f, %.1f) mm\n", cw[0], cw[1], cw[2]);
        std::printf("  low board shot %s: RMS %.3f px; high board shot %s: RMS %.3f px\n",
                    c.low.image.c_str(), c.low.rmsPx, c.high.image.c_str(), c.high.rmsPx);
    }
    std::printf(
        "high board: %.2f mm above the low one, tilted %.3f deg; left and right cameras alone agree to "
        "%.2f mm (max corner distance), heights differ by %+.2f mm\n",
        cal.highBoardHeightMm, cal.highBoardTiltDeg, cal.highLeftRightMaxMm, cal.highLeftRightHeightMm);
    if (cal.givenLowHeightMm && cal.givenHighHeightMm) {
        const double given = *cal.givenHighHeightMm - *cal.givenLowHeightMm;
        std::printf(
            "given heights: low %.1f mm, high %.1f mm (separation %.1f mm; measured minus given %+.2f mm)\n",
            *cal.givenLowHeightMm, *cal.givenHighHeightMm, given, cal.highBoardHeightMm - given);
    }
    std::printf("station fit RMS %.3f px (both cameras, both boards)\n", cal.stationRmsPx);
}

int run(const Options& opt) {
    // ---- Configuration: board, heights, intrinsics.
    BoardSpec board;
    std::optional<double> lowMm = opt.lowMm, highMm = opt.highMm, cameraMm = opt.cameraMm;
    std::array<std::optional<Intrinsics>, 2> given;
    std::array<std::optional<cv::Size>, 2> sizes;
    if (!opt.configPath.empty()) {
        const config::ConfigResult cr = config::loadConfigFile(opt.configPath);
        if (!cr.ok()) {
            std::fprintf(stderr, "hotgauge calibrate: %s\n", cr.error.c_str());
            return kExitConfig;
        }
        board = cr.config->station.board;
        if (!lowMm && !highMm) {
            lowMm = cr.config->station.lowBoardHeightMm;
            highMm = cr.config->station.highBoardHeightMm;
        }
        if (!cameraMm && cr.config->station.cameraHeightMm != 0) cameraMm = cr.config->station.cameraHeightMm;
        for (Side s : {Side::Left, Side::Right}) {
            const config::CameraConfig& cc = cr.config->camera(s);
            const size_t k = static_cast<size_t>(sideIndex(s));
            given[k] = cc.intrinsics;
            if (cc.widthPx > 0 && cc.heightPx > 0) sizes[k] = cv::Size(cc.widthPx, cc.heightPx);
        }
    }
    if (opt.boardSize) {
        board.innerCornersX = opt.boardSize->innerCornersX;
        board.innerCornersY = opt.boardSize->innerCornersY;
    }
    if (opt.squareMm) board.squareMm = *opt.squareMm;
    if (!lowMm || !highMm) {
        std::fprintf(
            stderr,
            "hotgauge calibrate: the plant heights of the board surfaces are required: give --low-height-mm "
            "and --high-height-mm (or --config with station.low_board_height_mm and high_board_height_mm); "
            "the measured separation is checked against them\n");
        return kExitUsage;
    }
    if (!(*highMm > *lowMm)) {
        std::fprintf(stderr,
                     "hotgauge calibrate: the high board height (%g mm) must be above the low one (%g mm)\n",
                     *highMm, *lowMm);
        return kExitUsage;
    }
    std::error_code ec;
    if (!fs::is_directory(opt.shotsDir, ec)) {
        std::fprintf(stderr, "hotgauge calibrate: %s: no such shots folder\n", opt.shotsDir.c_str());
        return kExitNoInput;
    }
    // Every board shot must be there before the slow part starts.
    std::string boardShot[2][2];  // [high][side]
    for (bool high : {false, true}) {
        for (Side s : {Side::Left, Side::Right}) {
            std::string& path = boardShot[high][sideIndex(s)];
            if (const std::string err = io::findShotsBoard(opt.shotsDir, high, s, path); !err.empty()) {
                std::fprintf(stderr, "hotgauge calibrate: %s (the %s board shot of the %s camera)\n",
                             err.c_str(), high ? "high" : "low", sideName(s));
                return kExitNoInput;
            }
        }
    }

    // ---- The shots: files behind loaders, read one at a time by the calibration.
    calib::ShotSet shots;
    for (Side s : {Side::Left, Side::Right}) {
        const size_t k = static_cast<size_t>(sideIndex(s));
        shots.givenIntrinsics[k] = given[k];
        shots.expectedSize[k] = sizes[k];
        if (!given[k]) {
            const std::string dir = io::shotsIntrinsicsDir(opt.shotsDir, s);
            const std::vector<std::string> files = io::listImages(dir);
            if (files.empty()) {
                std::fprintf(stderr,
                             "hotgauge calibrate: %s: no intrinsics shots (png, jpg, tif, bmp, pgm) for the "
                             "%s camera, "
                             "and no intrinsics for it in a config\n",
                             dir.c_str(), sideName(s));
                return kExitNoInput;
            }
            for (const std::string& f : files) shots.intrinsics[k].push_back(fileShot(f, opt.shotsDir));
        }
        shots.low[k] = fileShot(boardShot[0][k], opt.shotsDir);
        shots.high[k] = fileShot(boardShot[1][k], opt.shotsDir);
    }
    calib::ShotOptions so;
    so.board = board;
    so.givenLowHeightMm = lowMm;
    so.givenHighHeightMm = highMm;
    so.separationToleranceMm = opt.toleranceMm;
    so.givenCameraHeightMm = cameraMm;
    so.cameraHeightToleranceMm = opt.cameraToleranceMm;
    so.acceptHeightMismatch = opt.acceptHeightMismatch;
    so.progress = [](const std::string& line) { std::fprintf(stderr, "calibrate: %s\n", line.c_str()); };
    const calib::ShotCalibration sc = calib::calibrateShots(shots, so);
    if (!sc.ok()) {
        if (sc.errorKind == calib::ShotError::HeightMismatch) {
            std::fprintf(
                stderr,
                "hotgauge calibrate: %s\nhotgauge calibrate: nothing written; if the heights are right and "
                "the fit is known good, --accept-height-mismatch writes it with this as a warning\n",
                sc.error.c_str());
            return kExitDataErr;
        }
        std::fprintf(stderr, "hotgauge calibrate: %s\n", sc.error.c_str());
        return sc.errorKind == calib::ShotError::BadImage ? kExitDataErr : kExitFailure;
    }
    calib::StationCalibration cal = sc.calibration;
    cal.createdUtc = utcNow();
    cal.toolVersion = kToolVersion;

    // ---- Write atomically: a reader sees the old file or the whole new one.
    const std::string err = io::writeFileAtomically(opt.outPath, config::renderCalibrationYaml(cal));
    if (!err.empty()) {
        std::fprintf(stderr, "hotgauge calibrate: %s\n", err.c_str());
        return kExitCantCreat;
    }
    printSummary(cal, opt.outPath);
    for (const std::string& w : cal.warnings)
        std::fprintf(stderr, "hotgauge calibrate: WARNING: %s\n", w.c_str());
    return kExitOk;
}

}  // namespace

int runCalibrate(const std::vector<std::string>& args) {
    Options opt;
    const int parsed = parseArgs(args, opt);
    if (parsed >= 0) return parsed;
    return run(opt);
}

}  // namespace hotgauge::tools
