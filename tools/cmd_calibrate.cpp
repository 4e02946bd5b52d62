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

#include "config/calibration_file.h"
#include "config/config.h"
#include "core/calibration.h"
#include "io/atomic_file.h"
#include "io/recording.h"
#include "tools/args.h"
#include "tools/commands.h"

namespace hotgauge::tools {
namespace {

namespace fs = std::filesystem;

constexpr const char* kToolVersion = "hotgauge " HOTGAUGE_VERSION;

struct Options {
    std::string shotsDir, outPath, configPath;
    std::optional<BoardSpec> boardSize;  // only innerCorners set
    std::optional<double> squareMm, lowMm, highMm;
    double toleranceMm = 3.0;
};

// Returns -1 when parsed, else an exit code (after printing the reason).
int parseArgs(const std::vector<std::string>& args, Options& o) {
    std::string board;
    double squareMm = 0, lowMm = 0, highMm = 0;
    ArgParser ap("calibrate", "calibrate --shots DIR --out FILE [options]",
                 "Calibrates both cameras and the low/high board positions from a shots folder:\n"
                 "  DIR/intrinsics/{left,right}/*.png   hand-held board views (optional when the\n"
                 "                                      config gives a camera's intrinsics)\n"
                 "  DIR/boards/{low,high}/{left,right}.png   the board lying at the two heights",
                 "exit codes: 0 ok, 1 calibration failed (board not found, too few views), 64 bad command\n"
                 "line, 65 bad images, 66 missing shots, 73 cannot write FILE, 78 bad config");
    ap.text("--shots", "DIR", &o.shotsDir, "the shots folder", true);
    ap.text("--out", "FILE", &o.outPath, "the calibration file to write (atomically)", true);
    ap.text("--config", "FILE", &o.configPath, "take the board, the heights and any camera intrinsics from it");
    ap.text("--board", "WxH", &board, "inner corners of the board (default 9x6, or the config's)");
    ap.number("--square-mm", "S", &squareMm, "square size in mm (default 80, or the config's)");
    ap.number("--low-height-mm", "H", &lowMm, "plant height of the low board surface (default: the config's)");
    ap.number("--high-height-mm", "H", &highMm, "plant height of the high board surface (default: the config's)");
    ap.number("--separation-tolerance-mm", "T", &o.toleranceMm,
              "warn when the measured low->high separation differs from the given one by more than T (default 3)");
    if (const int rc = ap.parse(args); rc >= 0) return rc;
    if (ap.given("--board")) {
        const size_t at = board.find('x');
        int w = 0, h = 0;
        const bool ok = at != std::string::npos &&
                        std::from_chars(board.data(), board.data() + at, w).ptr == board.data() + at &&
                        std::from_chars(board.data() + at + 1, board.data() + board.size(), h).ptr ==
                            board.data() + board.size();
        if (!ok || w < 3 || h < 3 || w > 100 || h > 100)
            return ap.fail(kExitUsage, "--board wants inner corners as WxH, e.g. 9x6, each 3..100; got '" + board + "'");
        BoardSpec b;
        b.innerCornersX = w;
        b.innerCornersY = h;
        o.boardSize = b;
    }
    if (ap.given("--square-mm")) {
        if (!(squareMm > 0)) return ap.fail(kExitUsage, "--square-mm wants a positive number");
        o.squareMm = squareMm;
    }
    if (ap.given("--low-height-mm")) o.lowMm = lowMm;
    if (ap.given("--high-height-mm")) o.highMm = highMm;
    if (!(o.toleranceMm > 0)) return ap.fail(kExitUsage, "--separation-tolerance-mm wants a positive number");
    return -1;
}

std::string relativeTo(const std::string& path, const std::string& base) {
    std::error_code ec;
    const fs::path rel = fs::relative(path, base, ec);
    return ec || rel.empty() ? path : rel.generic_string();
}

std::string sizeText(cv::Size s) { return std::to_string(s.width) + " x " + std::to_string(s.height); }

std::string utcNow() {
    const std::time_t t = std::time(nullptr);
    std::tm tm{};
    gmtime_r(&t, &tm);
    char buf[32];
    std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
    return buf;
}

struct Failure {
    int code;
    std::string message;
};

// The image size a camera's shots must all have: from the config, else the first image read.
struct SizeGuard {
    std::optional<cv::Size> size;
    std::string from;  // what fixed it

    std::optional<Failure> check(const cv::Mat& img, const std::string& path) {
        const cv::Size s = img.size();
        if (!size) {
            size = s;
            from = path;
            return std::nullopt;
        }
        if (s != *size) {
            return Failure{kExitDataErr, path + ": image is " + sizeText(s) + " px, but " + from + " is " +
                                             sizeText(*size) + " px (all shots of one camera must have one size)"};
        }
        return std::nullopt;
    }
};

// Reads one camera's intrinsics shots, detects the board in each and calibrates.
std::optional<Failure> calibrateCamera(const Options& opt, Side side, const BoardSpec& board, SizeGuard& size,
                                       calib::CameraCalibration& out) {
    const std::string dir = io::shotsIntrinsicsDir(opt.shotsDir, side);
    const std::vector<std::string> files = io::listImages(dir);
    const char* name = sideName(side);
    if (files.empty()) {
        return Failure{kExitNoInput, dir + ": no intrinsics shots (png, jpg, tif, bmp, pgm) for the " +
                                         std::string(name) + " camera, and no intrinsics for it in a config"};
    }
    std::vector<calib::NamedCorners> views;
    std::vector<calib::RejectedView> notFound;
    for (size_t k = 0; k < files.size(); ++k) {
        cv::Mat img;
        const std::string err = io::readImage(files[k], img);
        if (!err.empty()) return Failure{kExitDataErr, err};
        if (auto f = size.check(img, files[k])) return f;
        const calib::BoardDetection d = calib::detectBoard(img, board);
        const std::string rel = relativeTo(files[k], opt.shotsDir);
        std::fprintf(stderr, "calibrate: %s intrinsics %zu/%zu %s: %s\n", name, k + 1, files.size(), rel.c_str(),
                     d.found ? "board found" : d.error.c_str());
        if (d.found) {
            views.push_back({rel, d.cornersPx});
        } else {
            notFound.push_back({rel, d.error});
        }
    }
    calib::IntrinsicsResult r = calib::calibrateIntrinsics(views, *size.size, board);
    r.rejected.insert(r.rejected.begin(), notFound.begin(), notFound.end());
    if (!r.ok) {
        std::string msg = std::string(name) + " camera: " + r.error;
        for (const calib::RejectedView& v : notFound) msg += "\n  rejected " + v.name + ": " + v.reason;
        return Failure{kExitFailure, msg};
    }
    out.intrinsics = r.intrinsics;
    out.intrinsicsSource = "shots";
    out.intrinsicsRmsPx = r.rmsPx;
    out.k3Fixed = r.k3Fixed;
    out.viewsUsed = r.used;
    out.viewsRejected = r.rejected;
    return std::nullopt;
}

std::optional<Failure> detectBoardShot(const Options& opt, bool high, Side side, const BoardSpec& board,
                                       SizeGuard& size, calib::NamedCorners& out) {
    const std::string path = io::shotsBoardPath(opt.shotsDir, high, side);
    std::error_code ec;
    if (!fs::exists(path, ec)) {
        return Failure{kExitNoInput, path + ": missing (the " + std::string(high ? "high" : "low") +
                                         " board shot of the " + sideName(side) + " camera)"};
    }
    cv::Mat img;
    const std::string err = io::readImage(path, img);
    if (!err.empty()) return Failure{kExitDataErr, err};
    if (auto f = size.check(img, path)) return f;
    const calib::BoardDetection d = calib::detectBoard(img, board);
    if (!d.found) return Failure{kExitFailure, path + ": " + d.error};
    out = {relativeTo(path, opt.shotsDir), d.cornersPx};
    return std::nullopt;
}

void printSummary(const calib::StationCalibration& cal, const std::string& outPath) {
    std::printf("calibration written to %s\n", outPath.c_str());
    for (Side s : {Side::Left, Side::Right}) {
        const calib::CameraCalibration& c = cal.camera(s);
        const Intrinsics& in = c.intrinsics;
        std::printf("%s camera (%d x %d px), intrinsics from %s:\n", sideName(s), in.imageSize.width,
                    in.imageSize.height, c.intrinsicsSource.c_str());
        std::printf("  fx %.2f  fy %.2f  cx %.2f  cy %.2f px; k1 %.5f k2 %.5f p1 %.6f p2 %.6f k3 %.5f%s\n", in.fxPx,
                    in.fyPx, in.cxPx, in.cyPx, in.k1, in.k2, in.p1, in.p2, in.k3, c.k3Fixed ? " (fixed)" : "");
        if (c.intrinsicsSource == "shots") {
            std::printf("  reprojection RMS %.3f px over %zu views\n", c.intrinsicsRmsPx, c.viewsUsed.size());
            for (const std::string& v : c.viewsUsed) std::printf("    used     %s\n", v.c_str());
            for (const calib::RejectedView& v : c.viewsRejected) {
                std::printf("    rejected %s: %s\n", v.name.c_str(), v.reason.c_str());
            }
        }
        const cv::Vec3d cw = c.centreWorldMm();
        std::printf("  centre in the world frame (%.1f, %.1f, %.1f) mm\n", cw[0], cw[1], cw[2]);
        std::printf("  low board shot %s: RMS %.3f px; high board shot %s: RMS %.3f px\n", c.low.image.c_str(),
                    c.low.rmsPx, c.high.image.c_str(), c.high.rmsPx);
    }
    std::printf("high board: %.2f mm above the low one, tilted %.3f deg; left and right cameras alone agree to "
                "%.2f mm (max corner distance), heights differ by %+.2f mm\n",
                cal.highBoardHeightMm, cal.highBoardTiltDeg, cal.highLeftRightMaxMm, cal.highLeftRightHeightMm);
    if (cal.givenLowHeightMm && cal.givenHighHeightMm) {
        const double given = *cal.givenHighHeightMm - *cal.givenLowHeightMm;
        std::printf("given heights: low %.1f mm, high %.1f mm (separation %.1f mm; measured minus given %+.2f mm)\n",
                    *cal.givenLowHeightMm, *cal.givenHighHeightMm, given, cal.highBoardHeightMm - given);
    }
    std::printf("station fit RMS %.3f px (both cameras, both boards)\n", cal.stationRmsPx);
}

int run(const Options& opt) {
    // ---- Configuration: board, heights, intrinsics.
    BoardSpec board;
    std::optional<double> lowMm = opt.lowMm, highMm = opt.highMm;
    std::array<std::optional<Intrinsics>, 2> given;
    std::array<SizeGuard, 2> sizes;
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
        for (Side s : {Side::Left, Side::Right}) {
            const config::CameraConfig& cc = cr.config->camera(s);
            const size_t k = static_cast<size_t>(sideIndex(s));
            given[k] = cc.intrinsics;
            if (cc.widthPx > 0 && cc.heightPx > 0) {
                sizes[k].size = cv::Size(cc.widthPx, cc.heightPx);
                sizes[k].from = "the config's cameras." + std::string(sideName(s)) + " (" + opt.configPath + ")";
            }
            if (given[k] && given[k]->imageSize.area() > 0 && !sizes[k].size) {
                sizes[k].size = given[k]->imageSize;
                sizes[k].from = "the config's cameras." + std::string(sideName(s)) + " (" + opt.configPath + ")";
            }
        }
    }
    if (opt.boardSize) {
        board.innerCornersX = opt.boardSize->innerCornersX;
        board.innerCornersY = opt.boardSize->innerCornersY;
    }
    if (opt.squareMm) board.squareMm = *opt.squareMm;
    if (lowMm.has_value() != highMm.has_value()) {
        std::fprintf(stderr, "hotgauge calibrate: give both --low-height-mm and --high-height-mm, or neither\n");
        return kExitUsage;
    }
    if (lowMm && !(*highMm > *lowMm)) {
        std::fprintf(stderr, "hotgauge calibrate: the high board height (%g mm) must be above the low one (%g mm)\n",
                     *highMm, *lowMm);
        return kExitUsage;
    }
    std::error_code ec;
    if (!fs::is_directory(opt.shotsDir, ec)) {
        std::fprintf(stderr, "hotgauge calibrate: %s: no such shots folder\n", opt.shotsDir.c_str());
        return kExitNoInput;
    }
    // Every board shot must be there before the slow part starts.
    for (bool high : {false, true}) {
        for (Side s : {Side::Left, Side::Right}) {
            const std::string path = io::shotsBoardPath(opt.shotsDir, high, s);
            if (!fs::exists(path, ec)) {
                std::fprintf(stderr, "hotgauge calibrate: %s: missing (the %s board shot of the %s camera)\n",
                             path.c_str(), high ? "high" : "low", sideName(s));
                return kExitNoInput;
            }
        }
    }

    // ---- Per camera: intrinsics, then the two board shots.
    calib::StationInput in;
    in.board = board;
    in.givenLowHeightMm = lowMm;
    in.givenHighHeightMm = highMm;
    in.separationToleranceMm = opt.toleranceMm;
    std::array<calib::CameraCalibration, 2> cams;
    auto fail = [](const Failure& f) {
        std::fprintf(stderr, "hotgauge calibrate: %s\n", f.message.c_str());
        return f.code;
    };
    for (Side s : {Side::Left, Side::Right}) {
        const size_t k = static_cast<size_t>(sideIndex(s));
        if (given[k]) {
            cams[k].intrinsics = *given[k];
            cams[k].intrinsicsSource = "config";
            cams[k].k3Fixed = false;
            std::fprintf(stderr, "calibrate: %s intrinsics from %s\n", sideName(s), opt.configPath.c_str());
        } else if (auto f = calibrateCamera(opt, s, board, sizes[k], cams[k])) {
            return fail(*f);
        }
        for (bool high : {false, true}) {
            calib::NamedCorners& nc = high ? in.high[k] : in.low[k];
            if (auto f = detectBoardShot(opt, high, s, board, sizes[k], nc)) return fail(*f);
            std::fprintf(stderr, "calibrate: %s %s board %s: board found\n", sideName(s), high ? "high" : "low",
                         nc.name.c_str());
        }
        cams[k].intrinsics.imageSize = *sizes[k].size;
        in.intrinsics[k] = cams[k].intrinsics;
    }

    // ---- The station: world frame, camera poses, the high board.
    const calib::StationResult st = calib::calibrateStation(in);
    if (!st.ok) return fail({kExitFailure, st.error});
    calib::StationCalibration cal = st.calibration;
    for (size_t k = 0; k < 2; ++k) {
        calib::CameraCalibration& c = cal.cameras[k];
        c.intrinsicsSource = cams[k].intrinsicsSource;
        c.intrinsicsRmsPx = cams[k].intrinsicsRmsPx;
        c.k3Fixed = cams[k].k3Fixed;
        c.viewsUsed = cams[k].viewsUsed;
        c.viewsRejected = cams[k].viewsRejected;
    }
    cal.createdUtc = utcNow();
    cal.toolVersion = kToolVersion;

    // ---- Write atomically: a reader sees the old file or the whole new one.
    const std::string err = io::writeFileAtomically(opt.outPath, config::renderCalibrationYaml(cal));
    if (!err.empty()) return fail({kExitCantCreat, err});
    printSummary(cal, opt.outPath);
    for (const std::string& w : cal.warnings) std::fprintf(stderr, "hotgauge calibrate: WARNING: %s\n", w.c_str());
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
