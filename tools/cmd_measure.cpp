// `hotgauge measure`: diameters of a whole recording, one CSV row per frame pair.
#include <cstdio>
#include <filesystem>

#include "common/args.h"
#include "common/engine.h"
#include "config/calibration_file.h"
#include "config/config.h"
#include "tools/commands.h"
#include "tools/measure_recording.h"

namespace hotgauge::tools {

int runMeasure(const std::vector<std::string>& args) {
    std::string calibrationPath, recordingDir, configPath, csvPath;
    double toleranceMs = 0, fps = 0;
    std::int64_t maxPairs = 0;
    bool quiet = false;
    ArgParser ap(
        "measure", "measure --calibration FILE --recording DIR --csv OUT [options]",
        "Measures every frame pair of a recording (docs/formats.md) with the calibration and writes\n"
        "one CSV row per pair: timestamp_ns,left_index,right_index,diameter_mm,diameter_planar_mm,\n"
        "height_mm,qr,profiles,spread_mm,valid. diameter_mm is the true diameter (tangent rays of both\n"
        "cameras), diameter_planar_mm the paper's planar method; valid = 0 rows carry no diameter (nan).",
        "exit codes: 0 ok, 1 measurement failed, 64 bad command line, 65 bad frames or calibration,\n"
        "66 missing recording or calibration, 73 cannot write the CSV, 78 bad config");
    ap.text("--calibration", "FILE", &calibrationPath, "calibration file from 'hotgauge calibrate'", true);
    ap.text("--recording", "DIR", &recordingDir, "recording folder (left/, right/, *_timestamps.csv)", true);
    ap.text(
        "--csv", "OUT", &csvPath,
        "CSV file to write (atomically; docs/formats.md; time_utc is empty: a recording has no wall clock)",
        true);
    ap.text("--config", "FILE", &configPath, "configuration (measurement settings); defaults when absent");
    ap.number(
        "--tolerance-ms", "MS", &toleranceMs,
        "pairing tolerance (default: the config's pairing.tolerance_ms, else half the left frame period)");
    ap.number("--fps", "HZ", &fps, "frame rate of video recordings that have no timestamps CSV");
    ap.integer("--frames", "N", &maxPairs, "measure only the first N pairs", 1, 100'000'000);
    ap.flag("--quiet", &quiet, "no progress line");
    if (const int rc = ap.parse(args); rc >= 0) return rc;

    const config::ConfigResult loaded = config::loadConfigOrDefaults(configPath);
    if (!loaded.ok()) return ap.fail(kExitConfig, loaded.error);
    const std::shared_ptr<const config::Config> cfg = loaded.config;
    if (std::error_code ec; !std::filesystem::is_regular_file(calibrationPath, ec))
        return ap.fail(kExitNoInput,
                       calibrationPath + ": no such calibration file (make one with 'hotgauge calibrate')");
    const config::CalibrationResult cal = config::loadCalibrationFile(calibrationPath);
    if (!cal.ok()) return ap.fail(kExitDataErr, cal.error);
    io::RecordingReader reader;
    if (const std::string err = reader.open(recordingDir, fps); !err.empty())
        return ap.fail(kExitNoInput, err);

    const cli::EngineResult built = cli::makeEngine(*cfg, *cal.calibration);
    if (!built.engine) return ap.fail(built.error);
    const measure::MeasurementEngine& engine = *built.engine;
    RecordingRunOptions ro;
    ro.toleranceNs = static_cast<std::int64_t>(
        (ap.given("--tolerance-ms") ? toleranceMs : cfg->pairing.toleranceMs) * 1e6);
    ro.maxPairs = maxPairs;
    ro.progress = !quiet;
    RecordingSummary summary;
    if (const std::optional<Error> err = measureRecording(engine, reader, ro, csvPath, summary))
        return ap.fail(*err);
    printSummary(stdout, summary);
    std::printf("wrote %s\n", csvPath.c_str());
    return kExitOk;
}

}  // namespace hotgauge::tools
