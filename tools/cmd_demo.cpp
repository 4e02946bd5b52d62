// `hotgauge demo`: the embedded default end to end — render the synthetic station, calibrate it
// from its own checkerboard shots, measure the recording and compare with the ground truth.
#include <cmath>
#include <cstdio>
#include <string>

#include "common/args.h"
#include "config/calibration_file.h"
#include "config/config.h"
#include "tools/commands.h"
#include "tools/measure_recording.h"

namespace hotgauge::tools {

int runDemo(const std::vector<std::string>& args) {
    std::string outDir = "hotgauge-demo";
    std::int64_t frames = 30;
    ArgParser ap(
        "demo", "demo [--out DIR] [--frames N]",
        "The embedded default, end to end: renders the synthetic dual-camera station (two 2704x1520\n"
        "cameras 2.5 m apart, 5 m above a 190 mm bar), calibrates it from its own checkerboard shots,\n"
        "measures every frame pair and prints the diameters beside the ground truth. The same steps\n"
        "by hand: hotgauge synth, hotgauge calibrate, hotgauge measure.",
        "exit codes: 0 ok (and every target met), 1 a step failed or a target was missed");
    ap.text("--out", "DIR", &outDir, "working folder (default ./hotgauge-demo)");
    ap.integer("--frames", "N", &frames, "frames to render and measure (default 30)", 1, 100000);
    if (const int rc = ap.parse(args); rc >= 0) return rc;

    std::printf("== 1/3 rendering the synthetic station into %s\n", outDir.c_str());
    std::fflush(stdout);
    if (int rc = runSynth({"--out", outDir, "--frames", std::to_string(frames)}); rc != kExitOk) return rc;
    const std::string calPath = outDir + "/calibration.yaml";
    std::printf("\n== 2/3 calibrating from %s/shots\n", outDir.c_str());
    std::fflush(stdout);
    // The rendered scene's boards lie at the default station's heights: the calibration checks its fit
    // against them.
    const config::StationConfig station = config::defaultConfig().station;
    if (int rc = runCalibrate({"--shots", outDir + "/shots", "--out", calPath, "--low-height-mm",
                               std::to_string(station.lowBoardHeightMm), "--high-height-mm",
                               std::to_string(station.highBoardHeightMm)});
        rc != kExitOk)
        return rc;

    std::printf("\n== 3/3 measuring %s/recording\n", outDir.c_str());
    const config::CalibrationResult cal = config::loadCalibrationFile(calPath);
    if (!cal.ok()) return ap.fail(kExitFailure, cal.error);
    io::RecordingReader reader;
    if (std::string err = reader.open(outDir + "/recording"); !err.empty()) return ap.fail(kExitFailure, err);
    const measure::MeasurementEngine engine(*cal.calibration,
                                            config::measureOptions(config::defaultConfig()));
    RecordingRunOptions ro;
    ro.progress = false;
    std::printf("%6s %9s %11s %9s %9s %12s %9s %7s\n", "frame", "true mm", "measured mm", "error mm",
                "planar mm", "height mm", "Q_R", "valid");
    ro.onPair = [](const PairReport& r) {
        const measure::Measurement& m = *r.measurement;
        const double truth = r.truth ? r.truth->diameterMm : std::nan("");
        if (m.valid)
            std::printf("%6lld %9.3f %11.3f %+9.3f %9.3f %12.2f %9.2f %7s\n",
                        static_cast<long long>(r.leftIndex), truth, m.diameterMm, m.diameterMm - truth,
                        m.diameterPlanarMm, m.heightMm, m.qr, "yes");
        else
            std::printf("%6lld %9.3f %11s %9s %9s %12s %9s %7s  (%s)\n", static_cast<long long>(r.leftIndex),
                        truth, "-", "-", "-", "-", "-", "no", m.invalidReason.c_str());
        std::fflush(stdout);
    };
    RecordingSummary s;
    // The demo's help promises 1 for any failed step, whatever its kind.
    if (const std::optional<Error> err = measureRecording(engine, reader, ro, outDir + "/diameters.csv", s))
        return ap.fail(kExitFailure, err->text);
    std::printf("\n");
    printSummary(stdout, s);
    // The measurement engine's accuracy targets (docs/accuracy.md), on this scene.
    const bool met = s.compared > 0 && s.rmsErrorMm <= 0.2 && s.maxErrorMm <= 0.6 && s.validWithoutBar == 0 &&
                     s.valid >= 0.95 * static_cast<double>(s.withBar);
    std::printf("targets: RMS <= 0.2 mm, max <= 0.6 mm, >= 95 %% of bar pairs valid -> %s\n",
                met ? "met" : "MISSED");
    std::printf("results: %s/diameters.csv, calibration: %s\n", outDir.c_str(), calPath.c_str());
    return met ? kExitOk : kExitFailure;
}

}  // namespace hotgauge::tools
