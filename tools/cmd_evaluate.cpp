// `hotgauge evaluate`: the fusion study on a recording — register each pair as the measurement
// does and hand it to the study (study/evaluate.h: every method, the metrics, the timing); write
// report.md, metrics.csv and the figure.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <optional>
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

struct EvaluateArgs {
    std::string calibrationPath, recordingDir, reportDir, configPath, wisdom;
    std::int64_t frames = 5, levels = 3, threads = 2;
    double fps = 0;
};

ArgParser makeParser(EvaluateArgs& a) {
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
    ap.text("--calibration", "FILE", &a.calibrationPath, "calibration file from 'hotgauge calibrate'", true);
    ap.text("--recording", "DIR", &a.recordingDir, "recording folder (docs/formats.md)", true);
    ap.text("--report", "DIR", &a.reportDir, "folder for report.md, metrics.csv and figure.png", true);
    ap.text("--config", "FILE", &a.configPath, "configuration (measurement settings); defaults when absent");
    ap.integer("--frames", "N", &a.frames, "pairs evaluated (the first N registered ones; default 5)", 1,
               100000);
    ap.integer("--levels", "N", &a.levels, "DWT decomposition levels (default 3)", 1, 10);
    ap.integer("--threads", "N", &a.threads, "FFTW threads (default 2)", 1, 64);
    ap.number("--fps", "HZ", &a.fps, "frame rate of video recordings that have no timestamps CSV");
    ap.text("--wisdom", "FILE", &a.wisdom, "FFTW wisdom file (default ~/.cache/hotgauge/fftw-wisdom)");
    return ap;
}

// What the study runs on, opened and checked before any frame is read.
struct EvaluateInputs {
    std::shared_ptr<const config::Config> config;
    std::shared_ptr<const calib::StationCalibration> calibration;
    io::RecordingReader reader;
    std::shared_ptr<const measure::MeasurementEngine> engine;
};

std::optional<Error> openInputs(const EvaluateArgs& a, EvaluateInputs& in) {
    const config::ConfigResult loaded = config::loadConfigOrDefaults(a.configPath);
    if (!loaded.ok()) return Error{ErrorKind::Config, loaded.error};
    in.config = loaded.config;
    if (!std::filesystem::exists(a.calibrationPath))
        return Error{ErrorKind::NoInput, a.calibrationPath + ": no such file"};
    const config::CalibrationResult cal = config::loadCalibrationFile(a.calibrationPath);
    if (!cal.ok()) return Error{ErrorKind::Data, cal.error};
    in.calibration = cal.calibration;
    if (const std::string err = in.reader.open(a.recordingDir, a.fps); !err.empty())
        return Error{ErrorKind::NoInput, err};
    std::error_code ec;
    std::filesystem::create_directories(a.reportDir, ec);
    if (ec) return Error{ErrorKind::CantCreate, a.reportDir + ": " + ec.message()};
    cli::EngineResult built = cli::makeEngine(*in.config, *in.calibration);
    if (!built.engine) return built.error;
    in.engine = std::move(built.engine);
    return {};
}

// The pairs of the recording, with the config's tolerance or half the left frame period.
std::optional<Error> pairFrames(const EvaluateArgs& a, EvaluateInputs& in,
                                std::vector<measure::FramePair>& pairs) {
    const auto left = io::pairingRefs(in.reader.stamps(Side::Left)),
               right = io::pairingRefs(in.reader.stamps(Side::Right));
    std::int64_t tol = static_cast<std::int64_t>(in.config->pairing.toleranceMs * 1e6);
    if (tol <= 0) tol = measure::halfMedianIntervalNs(left);
    if (tol <= 0)
        return Error{ErrorKind::Data, a.recordingDir + ": too few left frames to find the frame period"};
    pairs = measure::pairAll(left, right, tol);
    return {};
}

// Pair by pair: measured, and when valid registered on its virtual board and added to the study,
// until the study has a.frames pairs. `skipped` counts the pairs with no valid measurement.
std::optional<Error> registerPairs(const EvaluateArgs& a, EvaluateInputs& in,
                                   const std::vector<measure::FramePair>& pairs, fusion::FusionStudy& study,
                                   int& skipped) {
    const CameraModel camL = in.calibration->cameraModel(Side::Left),
                      camR = in.calibration->cameraModel(Side::Right);
    const cv::Size size = camL.intrinsics.imageSize;
    measure::TrackState track;
    cv::Mat map, frameL, frameR, gl, gr, reg;
    double mapLambda = std::nan("");
    Progress progress("evaluate");
    for (size_t k = 0; k < pairs.size() && study.pairs() < a.frames; ++k) {
        if (std::string err =
                in.reader.readFrame(Side::Left, static_cast<size_t>(pairs[k].left.position), frameL);
            !err.empty())
            return Error{ErrorKind::Data, err};
        if (std::string err =
                in.reader.readFrame(Side::Right, static_cast<size_t>(pairs[k].right.position), frameR);
            !err.empty())
            return Error{ErrorKind::Data, err};
        if (frameL.size() != size || frameR.size() != camR.intrinsics.imageSize)
            return Error{ErrorKind::Data,
                         a.recordingDir + ": frame size differs from the calibration's cameras"};
        const measure::Measurement m = in.engine->measure(frameL, frameR, track);
        if (!m.valid) {
            ++skipped;
            continue;
        }
        const measure::VirtualBoard board = in.engine->boards().interpolate(m.lambda);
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
            return Error{ErrorKind::Failure, err};
        progress.show("pairs", study.pairs(), a.frames);
    }
    if (study.pairs() == 0)
        return Error{ErrorKind::Failure,
                     "no pair of " + a.recordingDir + " gave a valid measurement to register"};
    return {};
}

// report.md, metrics.csv and figure.png into the report folder; the report also on stdout.
std::optional<Error> writeReport(const EvaluateArgs& a, const fusion::FusionStudy& study, int skipped) {
    const std::string command = "hotgauge evaluate --calibration " + a.calibrationPath + " --recording " +
                                a.recordingDir + " --frames " + std::to_string(a.frames) + " --report " +
                                a.reportDir;
    const std::string md = study.reportMarkdown({a.recordingDir, command, skipped});
    const std::string csv = study.metricsCsv();
    for (const auto& [name, text] :
         {std::pair<std::string, const std::string*>{"report.md", &md}, {"metrics.csv", &csv}})
        if (std::string err = io::writeFileAtomically(a.reportDir + "/" + name, *text); !err.empty())
            return Error{ErrorKind::CantCreate, std::move(err)};
    if (std::string err = io::writeImage(a.reportDir + "/figure.png", study.figure()); !err.empty())
        return Error{ErrorKind::CantCreate, std::move(err)};
    std::fputs(md.c_str(), stdout);
    std::printf("\nwrote %s/report.md, metrics.csv, figure.png\n", a.reportDir.c_str());
    return {};
}

}  // namespace

int runEvaluate(const std::vector<std::string>& args) {
    EvaluateArgs a;
    ArgParser ap = makeParser(a);
    if (const int rc = ap.parse(args); rc >= 0) return rc;
    EvaluateInputs in;
    if (std::optional<Error> err = openInputs(a, in)) return ap.fail(*err);
    std::vector<measure::FramePair> pairs;
    if (std::optional<Error> err = pairFrames(a, in, pairs)) return ap.fail(*err);

    const std::string wp = wisdomPath(a.wisdom);
    loadWisdom(wp);
    fusion::FuserOptions fo;
    fo.fft.threads = static_cast<int>(a.threads);
    fo.dwtLevels = static_cast<int>(a.levels);
    fusion::FusionStudy study(in.calibration->cameraModel(Side::Left).intrinsics.imageSize, fo);
    saveWisdom(wp);

    int skipped = 0;
    if (std::optional<Error> err = registerPairs(a, in, pairs, study, skipped)) return ap.fail(*err);
    if (std::optional<Error> err = writeReport(a, study, skipped)) return ap.fail(*err);
    return kExitOk;
}

}  // namespace hotgauge::tools
