// `hotgauge calibrate`: intrinsics and the low/high board poses from a shots folder -> calibration file.
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/args.h"
#include "config/calibration_file.h"
#include "config/config.h"
#include "core/calibration.h"
#include "core/calibration_shots.h"
#include "core/measure/expected_sigma.h"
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

// What the options are read into before they become Options (given or not is the parser's).
struct RawArgs {
    int boardX = 0, boardY = 0;
    double squareMm = 0, lowMm = 0, highMm = 0, cameraMm = 0;
};

ArgParser makeParser(Options& o, RawArgs& raw) {
    ArgParser ap(
        "calibrate", "calibrate --shots DIR --out FILE [options]",
        "Calibrates both cameras and the low/high board positions from a shots folder:\n"
        "  DIR/intrinsics/{left,right}/*.png   hand-held board views (optional when the\n"
        "                                      config gives a camera's intrinsics)\n"
        "  DIR/boards/{low,high}/{left,right}.png   the board lying at the two heights\n"
        "Images may be .png, .jpg/.jpeg, .tif/.tiff, .bmp or .pgm (docs/formats.md).\n"
        "It then prints, by bar direction, the diameter's expected sigma for a bar of\n"
        "tolerance.nominal_mm between the boards (where this station can measure), and warns when\n"
        "station.bar_direction_deg lies where it is above half of measurement.max_diameter_sigma_mm.",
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
    ap.size("--board", "WxH", &raw.boardX, &raw.boardY,
            "inner corners of the board, not squares: 10x7 squares are 9x6 (default 9x6, or the config's)", 3,
            100);
    ap.number("--square-mm", "S", &raw.squareMm, "square size in mm (default 80, or the config's)");
    ap.number("--low-height-mm", "H", &raw.lowMm,
              "plant height of the low board surface (required, or the config's)");
    ap.number("--high-height-mm", "H", &raw.highMm,
              "plant height of the high board surface (required, or the config's)");
    ap.number("--separation-tolerance-mm", "T", &o.toleranceMm,
              "the measured low->high separation may differ from the given one by T (default 3)");
    ap.number(
        "--camera-height-mm", "H", &raw.cameraMm,
        "plant height of the cameras' optical centres, checked (default: the config's camera_height_mm)");
    ap.number("--camera-height-tolerance-mm", "T", &o.cameraToleranceMm,
              "the cameras' measured heights may differ from the given one by T (default 50)");
    ap.flag("--accept-height-mismatch", &o.acceptHeightMismatch,
            "write the calibration although it disagrees with the given heights (a warning in the file)");
    return ap;
}

// The parsed options into `o`, checked.
std::optional<Error> takeArgs(const ArgParser& ap, const RawArgs& raw, Options& o) {
    if (ap.given("--board")) {
        BoardSpec b;
        b.innerCornersX = raw.boardX;
        b.innerCornersY = raw.boardY;
        o.boardSize = b;
    }
    if (ap.given("--square-mm")) {
        if (!(raw.squareMm > 0)) return Error{ErrorKind::Usage, "--square-mm wants a positive number"};
        o.squareMm = raw.squareMm;
    }
    if (ap.given("--low-height-mm")) o.lowMm = raw.lowMm;
    if (ap.given("--high-height-mm")) o.highMm = raw.highMm;
    if (ap.given("--camera-height-mm")) o.cameraMm = raw.cameraMm;
    if (!(o.toleranceMm > 0))
        return Error{ErrorKind::Usage, "--separation-tolerance-mm wants a positive number"};
    if (!(o.cameraToleranceMm > 0))
        return Error{ErrorKind::Usage, "--camera-height-tolerance-mm wants a positive number"};
    return {};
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

// ---- Where the station can measure (issue #18, "At commissioning"; docs/calibration.md) ------------

constexpr double kTableStepDeg = 15.0;

enum class Verdict { Measures, Marginal, CannotMeasure };

Verdict verdictOf(const measure::ExpectedSigma& e, double limitMm) {
    if (!e.ok || !(e.diameterMm <= limitMm)) return Verdict::CannotMeasure;
    return e.diameterMm > 0.5 * limitMm ? Verdict::Marginal : Verdict::Measures;
}

const char* verdictText(Verdict v) {
    switch (v) {
        case Verdict::Measures:
            return "measures";
        case Verdict::Marginal:
            return "marginal";
        case Verdict::CannotMeasure:
            break;
    }
    return "cannot measure";
}

// The bar the table is for: tolerance.nominal_mm, its axis midway between the board surfaces.
measure::ExpectedBar tableBar(const calib::StationCalibration& cal, const config::Config& cfg,
                              double directionDeg) {
    measure::ExpectedBar bar;
    bar.diameterMm = cfg.tolerance.nominalMm;
    bar.axisHeightMm = 0.5 * cal.highBoardHeightMm;
    bar.directionDeg = directionDeg;
    return bar;
}

void printSigmaTable(const calib::StationCalibration& cal, const config::Config& cfg) {
    const measure::MeasureOptions options = config::measureOptions(cfg);
    const double limitMm = options.maxDiameterSigmaMm;
    std::printf(
        "where this station can measure: expected 1-sigma of a %.1f mm bar %.0f mm above the low board "
        "by its direction from the board's x axis (limit %.3f mm, measurement.max_diameter_sigma_mm)\n",
        cfg.tolerance.nominalMm, 0.5 * cal.highBoardHeightMm, limitMm);
    std::printf("  direction  diameter mm  height mm  verdict\n");
    for (double deg = 0.0; deg <= 180.0; deg += kTableStepDeg) {
        const measure::ExpectedSigma e = measure::expectedSigma(cal, options, tableBar(cal, cfg, deg));
        const Verdict v = verdictOf(e, limitMm);
        if (e.ok)
            std::printf("  %5.0f deg  %11.3f  %9.2f  %s\n", deg, e.diameterMm, e.heightMm, verdictText(v));
        else
            std::printf("  %5.0f deg  %11s  %9s  %s\n", deg, "-", "-", verdictText(v));
    }
}

// A warning when station.bar_direction_deg lies where the station measures the diameter poorly.
std::optional<std::string> directionWarning(const calib::StationCalibration& cal, const config::Config& cfg) {
    const double deg = cfg.station.barDirectionDeg;
    if (deg < 0) return std::nullopt;
    const measure::MeasureOptions options = config::measureOptions(cfg);
    const double limitMm = options.maxDiameterSigmaMm;
    const measure::ExpectedSigma e = measure::expectedSigma(cal, options, tableBar(cal, cfg, deg));
    constexpr const char* kCannotMeasure =
        "the station cannot measure a bar in that direction, its pairs will be refused (the cameras' "
        "baseline runs too near it)";
    char buf[400];
    switch (verdictOf(e, limitMm)) {
        case Verdict::Measures:
            return std::nullopt;
        case Verdict::Marginal:
            std::snprintf(buf, sizeof buf,
                          "station.bar_direction_deg %g: the diameter's expected sigma there is %.3f mm, "
                          "above half of measurement.max_diameter_sigma_mm (%.3f mm): pairs noisier or more "
                          "blurred than nominal may be refused",
                          deg, e.diameterMm, limitMm);
            break;
        case Verdict::CannotMeasure:
            if (e.ok)
                std::snprintf(buf, sizeof buf,
                              "station.bar_direction_deg %g: the diameter's expected sigma there is %.3f mm, "
                              "above measurement.max_diameter_sigma_mm (%.3f mm): %s",
                              deg, e.diameterMm, limitMm, kCannotMeasure);
            else
                std::snprintf(buf, sizeof buf, "station.bar_direction_deg %g: %s", deg, kCannotMeasure);
            break;
    }
    return std::string(buf);
}

// What the calibration is given besides the images: from the config, overridden by the options.
struct Inputs {
    // The config named by --config, else the defaults: the bar and the limit of the table.
    std::shared_ptr<const config::Config> config =
        std::make_shared<const config::Config>(config::defaultConfig());
    BoardSpec board;
    std::optional<double> lowMm, highMm, cameraMm;
    std::array<std::optional<Intrinsics>, 2> given;  // by sideIndex
    std::array<std::optional<cv::Size>, 2> sizes;
};

// The config's board, heights and camera intrinsics, when --config names one.
std::optional<Error> readConfig(const std::string& path, Inputs& in) {
    const config::ConfigResult cr = config::loadConfigFile(path);
    if (!cr.ok()) return Error{ErrorKind::Config, cr.error};
    in.config = cr.config;
    const config::StationConfig& station = cr.config->station;
    in.board = station.board;
    if (!in.lowMm && !in.highMm) {
        in.lowMm = station.lowBoardHeightMm;
        in.highMm = station.highBoardHeightMm;
    }
    if (!in.cameraMm && station.cameraHeightMm != 0) in.cameraMm = station.cameraHeightMm;
    for (Side s : {Side::Left, Side::Right}) {
        const config::CameraConfig& cc = cr.config->camera(s);
        const size_t k = static_cast<size_t>(sideIndex(s));
        in.given[k] = cc.intrinsics;
        if (cc.widthPx > 0 && cc.heightPx > 0) in.sizes[k] = cv::Size(cc.widthPx, cc.heightPx);
    }
    return {};
}

// Board, heights and intrinsics from the config and the options; the heights are required.
std::optional<Error> readInputs(const Options& opt, Inputs& in) {
    in.lowMm = opt.lowMm;
    in.highMm = opt.highMm;
    in.cameraMm = opt.cameraMm;
    if (!opt.configPath.empty())
        if (std::optional<Error> err = readConfig(opt.configPath, in)) return err;
    if (opt.boardSize) {
        in.board.innerCornersX = opt.boardSize->innerCornersX;
        in.board.innerCornersY = opt.boardSize->innerCornersY;
    }
    if (opt.squareMm) in.board.squareMm = *opt.squareMm;
    if (!in.lowMm || !in.highMm)
        return Error{ErrorKind::Usage,
                     "the plant heights of the board surfaces are required: give --low-height-mm and "
                     "--high-height-mm (or --config with station.low_board_height_mm and "
                     "high_board_height_mm); the measured separation is checked against them"};
    if (!(*in.highMm > *in.lowMm)) {
        char buf[160];
        std::snprintf(buf, sizeof buf, "the high board height (%g mm) must be above the low one (%g mm)",
                      *in.highMm, *in.lowMm);
        return Error{ErrorKind::Usage, buf};
    }
    return {};
}

// Every image of the shots folder behind a loader, read one at a time by the calibration. All
// of them are looked for before the slow part starts.
std::optional<Error> findShots(const std::string& shotsDir, const Inputs& in, calib::ShotSet& shots) {
    std::error_code ec;
    if (!fs::is_directory(shotsDir, ec))
        return Error{ErrorKind::NoInput, shotsDir + ": no such shots folder"};
    std::string boardShot[2][2];  // [high][side]
    for (bool high : {false, true}) {
        for (Side s : {Side::Left, Side::Right}) {
            std::string& path = boardShot[high][sideIndex(s)];
            if (const std::string err = io::findShotsBoard(shotsDir, high, s, path); !err.empty())
                return Error{ErrorKind::NoInput, err + " (the " + (high ? "high" : "low") +
                                                     " board shot of the " + sideName(s) + " camera)"};
        }
    }
    for (Side s : {Side::Left, Side::Right}) {
        const size_t k = static_cast<size_t>(sideIndex(s));
        shots.givenIntrinsics[k] = in.given[k];
        shots.expectedSize[k] = in.sizes[k];
        if (!in.given[k]) {
            const std::string dir = io::shotsIntrinsicsDir(shotsDir, s);
            const std::vector<std::string> files = io::listImages(dir);
            if (files.empty())
                return Error{ErrorKind::NoInput,
                             dir + ": no intrinsics shots (png, jpg, tif, bmp, pgm) for the " + sideName(s) +
                                 " camera, and no intrinsics for it in a config"};
            for (const std::string& f : files) shots.intrinsics[k].push_back(fileShot(f, shotsDir));
        }
        shots.low[k] = fileShot(boardShot[0][k], shotsDir);
        shots.high[k] = fileShot(boardShot[1][k], shotsDir);
    }
    return {};
}

calib::ShotOptions shotOptions(const Options& opt, const Inputs& in) {
    calib::ShotOptions so;
    so.board = in.board;
    so.givenLowHeightMm = in.lowMm;
    so.givenHighHeightMm = in.highMm;
    so.separationToleranceMm = opt.toleranceMm;
    so.givenCameraHeightMm = in.cameraMm;
    so.cameraHeightToleranceMm = opt.cameraToleranceMm;
    so.acceptHeightMismatch = opt.acceptHeightMismatch;
    so.progress = [](const std::string& line) { std::fprintf(stderr, "calibrate: %s\n", line.c_str()); };
    return so;
}

// A failed calibration as the command reports it; a height mismatch with the way out.
Error shotError(const calib::ShotCalibration& sc) {
    switch (sc.errorKind) {
        case calib::ShotError::HeightMismatch:
            return {ErrorKind::Data,
                    sc.error +
                        "\nhotgauge calibrate: nothing written; if the heights are right and the "
                        "fit is known good, --accept-height-mismatch writes it with this as a "
                        "warning"};
        case calib::ShotError::BadImage:
            return {ErrorKind::Data, sc.error};
        case calib::ShotError::None:
        case calib::ShotError::Failed:
            break;
    }
    return {ErrorKind::Failure, sc.error};
}

std::optional<Error> calibrate(const Options& opt) {
    Inputs in;
    if (std::optional<Error> err = readInputs(opt, in)) return err;
    calib::ShotSet shots;
    if (std::optional<Error> err = findShots(opt.shotsDir, in, shots)) return err;
    const calib::ShotCalibration sc = calib::calibrateShots(shots, shotOptions(opt, in));
    if (!sc.ok()) return shotError(sc);
    calib::StationCalibration cal = sc.calibration;
    cal.createdUtc = utcNow();
    cal.toolVersion = kToolVersion;
    if (std::optional<std::string> w = directionWarning(cal, *in.config))
        cal.warnings.push_back(std::move(*w));

    // Atomically: a reader sees the old file or the whole new one.
    if (std::string err = io::writeFileAtomically(opt.outPath, config::renderCalibrationYaml(cal));
        !err.empty())
        return Error{ErrorKind::CantCreate, std::move(err)};
    printSummary(cal, opt.outPath);
    printSigmaTable(cal, *in.config);
    for (const std::string& w : cal.warnings)
        std::fprintf(stderr, "hotgauge calibrate: WARNING: %s\n", w.c_str());
    return {};
}

}  // namespace

int runCalibrate(const std::vector<std::string>& args) {
    Options opt;
    RawArgs raw;
    ArgParser ap = makeParser(opt, raw);
    if (const int rc = ap.parse(args); rc >= 0) return rc;
    if (std::optional<Error> err = takeArgs(ap, raw, opt)) return ap.fail(*err);
    if (std::optional<Error> err = calibrate(opt)) return ap.fail(*err);
    return kExitOk;
}

}  // namespace hotgauge::tools
