// `hotgauge evaluate`: the fusion study on a recording — register each pair as the measurement
// does and hand it to the study (study/evaluate.h: every method, the metrics, the timing); write
// report.md, metrics.csv and the figure.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "common/args.h"
#include "common/engine.h"
#include "config/calibration_file.h"
#include "config/config.h"
#include "core/image_util.h"
#include "core/measure/measure.h"
#include "core/measure/pairing.h"
#include "core/measure/registration.h"
#include "io/atomic_file.h"
#include "io/recording.h"
#include "study/evaluate.h"
#include "tools/commands.h"
#include "tools/fft_wisdom.h"
#include "tools/progress.h"

namespace hotgauge::tools {

namespace {

// Grey levels 0..255 whatever the recording's depth, as float.
void toUnitGrey(const cv::Mat& frame, cv::Mat& out) {
    cv::Mat g;
    toGrey(frame, g);
    g.convertTo(out, CV_32F, g.depth() == CV_16U ? 1.0 / 257.0 : 1.0);
}

}  // namespace

int runEvaluate(const std::vector<std::string>& args) {
    std::string calibrationPath, recordingDir, reportDir, configPath, wisdom;
    std::int64_t frames = 5, levels = 3, threads = 2;
    double fps = 0;
    ArgParser ap(
        "evaluate", "evaluate --calibration FILE --recording DIR --report DIR [--frames N] [options]",
        "The fusion study of docs/fusion.md on a recording. Each frame pair is measured as\n"
        "'hotgauge measure' does; the virtual board it chooses registers the whole right frame onto\n"
        "the left one (left pixel -> undistorted -> board homography -> right pixel, bilinear). The\n"
        "registered pair is fused with FFT, DWT2, DWT4 and DWT16; EN, SD, SF, AG, MI, FMI and SCD are\n"
        "computed (sources: the left and the registered right image) for the left image, the\n"
        "registered right image and each fused result, averaged over the pairs, and each method is\n"
        "timed. Writes DIR/report.md (Tables 1 and 2 as in the paper: methods as columns, the best\n"
        "value per row in bold), DIR/metrics.csv and DIR/figure.png (left, registered right, FFT-\n"
        "and DWT16-fused band side by side).",
        "exit codes: 0 ok, 1 no pair could be registered, 64 bad command line, 65 bad frames or\n"
        "calibration, 66 missing recording or calibration, 73 cannot write the report, 78 bad config");
    ap.text("--calibration", "FILE", &calibrationPath, "calibration file from 'hotgauge calibrate'", true);
    ap.text("--recording", "DIR", &recordingDir, "recording folder (docs/formats.md)", true);
    ap.text("--report", "DIR", &reportDir, "folder for report.md, metrics.csv and figure.png", true);
    ap.text("--config", "FILE", &configPath, "configuration (measurement settings); defaults when absent");
    ap.integer("--frames", "N", &frames, "pairs evaluated (the first N registered ones; default 5)", 1,
               100000);
    ap.integer("--levels", "N", &levels, "DWT decomposition levels (default 3)", 1, 10);
    ap.integer("--threads", "N", &threads, "FFTW threads (default 2)", 1, 64);
    ap.number("--fps", "HZ", &fps, "frame rate of video recordings that have no timestamps CSV");
    ap.text("--wisdom", "FILE", &wisdom, "FFTW wisdom file (default ~/.cache/hotgauge/fftw-wisdom)");
    if (const int rc = ap.parse(args); rc >= 0) return rc;

    const config::ConfigResult loaded = config::loadConfigOrDefaults(configPath);
    if (!loaded.ok()) return ap.fail(kExitConfig, loaded.error);
    const std::shared_ptr<const config::Config> cfg = loaded.config;
    if (!std::filesystem::exists(calibrationPath))
        return ap.fail(kExitNoInput, calibrationPath + ": no such file");
    const config::CalibrationResult cal = config::loadCalibrationFile(calibrationPath);
    if (!cal.ok()) return ap.fail(kExitDataErr, cal.error);
    io::RecordingReader reader;
    if (const std::string err = reader.open(recordingDir, fps); !err.empty())
        return ap.fail(kExitNoInput, err);
    std::error_code ec;
    std::filesystem::create_directories(reportDir, ec);
    if (ec) return ap.fail(kExitCantCreat, reportDir + ": " + ec.message());

    const cli::EngineResult built = cli::makeEngine(*cfg, *cal.calibration);
    if (!built.engine) return ap.fail(built.error);
    const measure::MeasurementEngine& engine = *built.engine;
    const CameraModel camL = cal.calibration->cameraModel(Side::Left),
                      camR = cal.calibration->cameraModel(Side::Right);
    const cv::Size size = camL.intrinsics.imageSize;
    const auto left = io::pairingRefs(reader.stamps(Side::Left)),
               right = io::pairingRefs(reader.stamps(Side::Right));
    std::int64_t tol = static_cast<std::int64_t>(cfg->pairing.toleranceMs * 1e6);
    if (tol <= 0) tol = measure::halfMedianIntervalNs(left);
    if (tol <= 0)
        return ap.fail(kExitDataErr, recordingDir + ": too few left frames to find the frame period");
    const std::vector<measure::FramePair> pairs = measure::pairAll(left, right, tol);

    const std::string wp = wisdomPath(wisdom);
    loadWisdom(wp);
    fusion::FuserOptions fo;
    fo.fft.threads = static_cast<int>(threads);
    fo.dwtLevels = static_cast<int>(levels);
    fusion::FusionStudy study(size, fo);
    saveWisdom(wp);

    measure::TrackState track;
    cv::Mat map, frameL, frameR, gl, gr, reg;
    double mapLambda = std::nan("");
    int skipped = 0;
    Progress progress("evaluate");
    for (size_t k = 0; k < pairs.size() && study.pairs() < frames; ++k) {
        if (std::string err =
                reader.readFrame(Side::Left, static_cast<size_t>(pairs[k].left.position), frameL);
            !err.empty())
            return ap.fail(kExitDataErr, err);
        if (std::string err =
                reader.readFrame(Side::Right, static_cast<size_t>(pairs[k].right.position), frameR);
            !err.empty())
            return ap.fail(kExitDataErr, err);
        if (frameL.size() != size || frameR.size() != camR.intrinsics.imageSize)
            return ap.fail(kExitDataErr,
                           recordingDir + ": frame size differs from the calibration's cameras");
        const measure::Measurement m = engine.measure(frameL, frameR, track);
        if (!m.valid) {
            ++skipped;
            continue;
        }
        const measure::VirtualBoard board = engine.boards().interpolate(m.lambda);
        if (!(m.lambda == mapLambda)) {
            // The engine's registration (core/measure/registration.h) over the whole left frame.
            measure::RegistrationGrid grid;
            grid.leftIdeal = false;
            measure::registrationMaps(camL, camR, board.rightToLeft, grid, size, nullptr, map);
            mapLambda = m.lambda;
        }
        toUnitGrey(frameL, gl);
        toUnitGrey(frameR, gr);
        cv::remap(gr, reg, map, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
        if (const std::string err = study.addPair(gl, reg, board.middleLeftPx); !err.empty())
            return ap.fail(kExitFailure, err);
        progress.show("pairs", study.pairs(), frames);
    }
    if (study.pairs() == 0)
        return ap.fail(kExitFailure, "no pair of " + recordingDir + " gave a valid measurement to register");

    const std::string command = "hotgauge evaluate --calibration " + calibrationPath + " --recording " +
                                recordingDir + " --frames " + std::to_string(frames) + " --report " +
                                reportDir;
    const std::string md = study.reportMarkdown({recordingDir, command, skipped});
    const std::string csv = study.metricsCsv();
    for (const auto& [name, text] :
         {std::pair<std::string, const std::string*>{"report.md", &md}, {"metrics.csv", &csv}})
        if (const std::string err = io::writeFileAtomically(reportDir + "/" + name, *text); !err.empty())
            return ap.fail(kExitCantCreat, err);
    if (const std::string err = io::writeImage(reportDir + "/figure.png", study.figure()); !err.empty())
        return ap.fail(kExitCantCreat, err);
    std::fputs(md.c_str(), stdout);
    std::printf("\nwrote %s/report.md, metrics.csv, figure.png\n", reportDir.c_str());
    return kExitOk;
}

}  // namespace hotgauge::tools
