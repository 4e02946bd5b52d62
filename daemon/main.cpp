// hotgauged: the measuring daemon. Two cameras (V4L2, a replayed recording or the synthetic
// station), the measuring pipeline, the measurements published as they come.
#include <pthread.h>

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "common/args.h"
#include "common/engine.h"
#include "common/exit_codes.h"
#include "config/calibration_file.h"
#include "config/config.h"
#include "config/setpoints_file.h"
#include "core/check.h"
#include "core/synth/rendered_calibration.h"
#include "daemon/sd_notify.h"
#include "daemon/watchdog.h"
#include "io/atomic_file.h"
#include "io/log.h"
#include "io/modbus_client.h"
#include "io/modbus_server.h"
#include "io/mono_clock.h"
#include "io/printable.h"
#include "io/process_setup.h"
#include "io/replay_source.h"
#include "io/synthetic_source.h"
#include "io/v4l2_source.h"
#include "pipeline/memory.h"
#include "pipeline/pipeline.h"
#include "pipeline/plc_interface.h"
#include "pipeline/sinks.h"

using namespace hotgauge;

namespace {

constexpr int kSummaryPeriodS = 10;

// One camera in the summary: every way a frame can miss being measured, so none is lost unseen.
std::string cameraFigures(const pipeline::CameraHealth& c) {
    return fmt::format("{} ({} dropped, {} unpaired, {} bad frames)", c.up ? "up" : "DOWN", c.dropped,
                       c.unpaired, c.errorFrames);
}

std::string summaryLine(const pipeline::PipelineStats& s, const pipeline::PublishedMeasurement& last,
                        const pipeline::AlarmState& alarms) {
    char diameter[64] = "no valid diameter";
    if (last.sequence && last.m.valid)
        std::snprintf(diameter, sizeof diameter, "diameter %.3f mm", last.m.diameterMm);
    else if (last.sequence && !last.m.invalidReason.empty())
        std::snprintf(diameter, sizeof diameter, "not valid (%.40s)", last.m.invalidReason.c_str());
    std::string a;
    if (alarms.active & pipeline::kUnder) a += " UNDER";
    if (alarms.active & pipeline::kOver) a += " OVER";
    if (alarms.active & pipeline::kWarning) a += " WARNING";
    char buf[640];
    std::snprintf(
        buf, sizeof buf,
        "%s; alarms%s (%lld raised); %.1f pairs/s, %lld published (%lld valid); "
        "latency p99 %.1f ms; cameras: left %s, right %s; pairing error p99 %.2f ms; resident %.1f MiB",
        diameter, a.empty() ? " none" : a.c_str(), static_cast<long long>(alarms.raisedCount), s.pairRateHz,
        static_cast<long long>(s.published), static_cast<long long>(s.valid), s.latency.p99Ms,
        cameraFigures(s.camera[0]).c_str(), cameraFigures(s.camera[1]).c_str(), s.pairSkew.p99Ms,
        pipeline::memoryFigures().rss);
    return buf;
}

io::V4l2Settings v4l2Settings(const config::CameraConfig& c, Side side) {
    io::V4l2Settings v;
    v.devicePath = c.devicePath;
    v.side = side;
    v.widthPx = c.widthPx;
    v.heightPx = c.heightPx;
    v.pixelFormat = c.pixelFormat;
    v.frameRateHz = c.frameRateHz;
    v.exposure100us = c.exposureUs > 0 ? static_cast<int>(c.exposureUs / 100.0 + 0.5) : -1;
    v.gain = c.gain;
    v.bufferCount = c.bufferCount;
    return v;
}

// "ADDR:PORT" (checked by the config rules or the option parser) into its parts.
bool splitHostPort(const std::string& s, std::string& host, int& port) {
    const auto colon = s.rfind(':');
    if (colon == std::string::npos || colon == 0) return false;
    host = s.substr(0, colon);
    if (host.size() > 2 && host.front() == '[' && host.back() == ']') host = host.substr(1, host.size() - 2);
    char* end = nullptr;
    const long p = std::strtol(s.c_str() + colon + 1, &end, 10);
    if (*end || p < 1 || p > 65535) return false;
    port = static_cast<int>(p);
    return true;
}

std::string stateDirOf(const config::Config& cfg) {
    if (!cfg.station.stateDir.empty()) return cfg.station.stateDir;
    // systemd's StateDirectory= sets this (possibly a colon-separated list: the first is ours).
    if (const char* sd = std::getenv("STATE_DIRECTORY"); sd && *sd) {
        const std::string v = sd;
        return v.substr(0, v.find(':'));
    }
    return "/var/lib/hotgauge";
}

// The config's tolerance.*: the setpoints until the PLC writes its own.
Setpoints configSetpoints(const config::Config& cfg) {
    Setpoints s;
    s.nominalMm = cfg.tolerance.nominalMm;
    s.toleranceMinusMm = cfg.tolerance.toleranceMinusMm;
    s.tolerancePlusMm = cfg.tolerance.tolerancePlusMm;
    s.warningFraction = cfg.tolerance.warningFraction;
    s.productId = cfg.tolerance.productId;
    return s;
}

// How many damaged setpoints files are kept aside (setpoints.yaml.bad.N, the newest).
constexpr int kBadFilesKept = 10;

struct InitialSetpoints {
    Setpoints values;
    bool fromPlc = false;  // kept from the last run (the PLC's), not the config's defaults
};

// The setpoints the PLC last wrote, or the config's. A damaged file is kept aside under a new
// number (never lost, never overwriting an older one) and the config's values apply.
InitialSetpoints initialSetpoints(const config::Config& cfg, const std::string& path, spdlog::logger& log) {
    InitialSetpoints init{configSetpoints(cfg), false};
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) return init;
    std::string text, readError;
    if (!io::readWholeFile(path, text, readError)) {
        log.error("{}; using the config's tolerance until the PLC writes setpoints",
                  io::printable(readError));
        return init;
    }
    const config::SetpointsResult r = config::parseSetpointsYaml(text, path);
    if (r.setpoints) {
        log.info("setpoints kept from the last run ({}): product {}, nominal {:.3f} mm", io::printable(path),
                 r.setpoints->productId, r.setpoints->nominalMm);
        return {*r.setpoints, true};
    }
    std::string moveError;
    const std::string aside = io::moveAside(path, kBadFilesKept, moveError);
    log.error("{}; using the config's tolerance until the PLC writes setpoints ({})", io::printable(r.error),
              aside.empty() ? io::printable(moveError) : "the file is kept as " + io::printable(aside));
    return init;
}

// Start-up: the state dir must take the setpoints' saves. "" when it does or when it need not
// (station.state_dir_mode optional: `kept` false, a warning), else the exit message.
std::string prepareStateDir(const config::Config& cfg, const std::string& dir,
                            const std::string& setpointsPath, bool& kept, spdlog::logger& log) {
    kept = true;
    if (std::string err = io::checkWritableDirectory(dir); !err.empty()) {
        if (cfg.station.stateDirMode == "required")
            return "the state dir for the PLC's setpoints: " + io::printable(err) +
                   " (station.state_dir_mode: optional runs without keeping them)";
        kept = false;
        log.warn(
            "the state dir is not usable: {}; the PLC's setpoints apply but are not kept over a restart "
            "(station.state_dir_mode optional; status bit 10 set)",
            io::printable(err));
        return {};
    }
    for (const std::string& f : io::removeStaleTemporaries(setpointsPath))
        log.info("removed {}, left by a process stopped while writing it", io::printable(f));
    return {};
}

using hotgauge::io::monoNowNs;

// The CSV's trouble for the status and the summary ("" when every row was written).
std::string csvTrouble(const pipeline::CsvFileSink* csv) {
    if (!csv || csv->rowsNotWritten() == 0) return {};
    return fmt::format("; CSV {}{} rows not written", csv->writing() ? "" : "NOT WRITING, ",
                       csv->rowsNotWritten());
}

// The service's figures for the second health block (registers 50-65).
pipeline::ServiceHealth serviceHealth(const io::ModbusServer& server, const pipeline::CsvFileSink* csv) {
    const io::ModbusServerStats m = server.stats();
    pipeline::ServiceHealth h;
    h.csvRowsNotWritten = csv ? csv->rowsNotWritten() : 0;
    h.refusedWrongUnit = m.wrongUnit;
    h.refusedBadAddress = m.badAddress;
    h.refusedBadFunction = m.badFunction;
    h.refusedBadQuantity = m.badQuantity;
    return h;
}

// STATUS= for systemctl status: one line, at most 200 bytes.
std::string statusText(const pipeline::PipelineStats& s, const pipeline::PublishedMeasurement& last,
                       const pipeline::AlarmState& alarms, const pipeline::CsvFileSink* csv) {
    char d[64];
    if (last.sequence && last.m.valid)
        std::snprintf(d, sizeof d, "%.3f mm", last.m.diameterMm);
    else
        std::snprintf(d, sizeof d, "no valid diameter");
    std::string a;
    if (alarms.active & pipeline::kUnder) a += " UNDER";
    if (alarms.active & pipeline::kOver) a += " OVER";
    if (alarms.active & pipeline::kWarning) a += " WARNING";
    char buf[256];
    std::snprintf(buf, sizeof buf, "%s; cameras L %s R %s; alarms%s; %.1f pairs/s", d,
                  s.camera[0].up ? "ok" : "DOWN", s.camera[1].up ? "ok" : "DOWN",
                  a.empty() ? " none" : a.c_str(), s.pairRateHz);
    return service::statusLine(buf + csvTrouble(csv));
}

bool isSetpointDefault(const std::string& key) {
    for (const char* d :
         {"tolerance.nominal_mm", "tolerance.tolerance_minus_mm", "tolerance.tolerance_plus_mm",
          "tolerance.warning_fraction", "tolerance.product_id"})
        if (key == d) return true;
    return false;
}

// SIGHUP: the file re-read and checked completely; what can change live changes between two
// measurements, what needs a restart is named and keeps its running value. The config's
// tolerance setpoints are defaults: they apply while no PLC setpoint is in force, else the PLC's
// stay (and the log says so). "" or why refused.
std::string reloadConfig(const std::string& path,
                         const std::function<config::Config(config::Config)>& withOverrides,
                         config::Config& running, const calib::StationCalibration& calibration,
                         pipeline::Pipeline& pipe, pipeline::PlcInterface& plc, spdlog::logger& log) {
    if (path.empty()) return "no --config file to re-read (the embedded defaults are running)";
    const config::ConfigResult r = config::loadConfigFile(path);
    if (!r.ok()) return r.error;
    config::Config next = withOverrides(*r.config);
    if (!io::setLogLevel(next.logging.level))
        return "logging.level '" + next.logging.level + "' is not a level";
    const std::vector<std::string> changed = config::changedKeys(running, next);
    if (changed.empty()) {
        log.info("SIGHUP: {} re-read, nothing changed", io::printable(path));
        return {};
    }
    // Live: the measurement, the alarm and bar rules, the tolerance defaults, the log level.
    auto live = [](const std::string& k) {
        for (const char* p : {"measurement.", "tolerance.", "bar_statistics.", "logging.", "service."})
            if (k.rfind(p, 0) == 0) return true;
        return false;
    };
    config::Config effective = running;
    effective.measurement = next.measurement;
    effective.tolerance = next.tolerance;
    effective.barStatistics = next.barStatistics;
    effective.logging = next.logging;
    effective.service = next.service;
    if (std::any_of(changed.begin(), changed.end(),
                    [](const std::string& k) { return k.rfind("measurement.", 0) == 0; })) {
        cli::EngineResult built = cli::makeEngine(effective, calibration);
        if (!built.engine) return built.error;
        pipe.setEngine(std::move(built.engine));
    }
    plc.setRules({effective.tolerance.debounceCount, effective.tolerance.hysteresisFraction,
                  effective.tolerance.latch == "latched"},
                 {effective.barStatistics.startCount, effective.barStatistics.endCount,
                  effective.barStatistics.headExclusionS, effective.barStatistics.tailExclusionS});
    const bool defaultsChanged = std::any_of(changed.begin(), changed.end(), isSetpointDefault);
    const bool plcHolds = defaultsChanged && plc.setDefaults(configSetpoints(effective)) ==
                                                 pipeline::DefaultsOutcome::PlcSetpointsInForce;
    std::string applied, restart, held;
    for (const std::string& k : changed) {
        std::string& list = !live(k) ? restart : plcHolds && isSetpointDefault(k) ? held : applied;
        list += list.empty() ? k : ", " + k;
    }
    running = effective;
    if (!applied.empty())
        log.info("SIGHUP: {} re-read; applied from the next measurement: {}", io::printable(path), applied);
    if (!held.empty()) {
        const Setpoints sp = plc.setpoints();
        log.info(
            "SIGHUP: {} re-read; not applied: {}: the PLC's setpoints stay in force (product {}, nominal "
            "{:.3f} "
            "mm, -{:.3f}/+{:.3f} mm); the config's tolerance setpoints are defaults until the PLC writes",
            io::printable(path), held, sp.productId, sp.nominalMm, sp.toleranceMinusMm, sp.tolerancePlusMm);
    }
    if (!restart.empty())
        log.warn(
            "SIGHUP: these need a restart to take effect (systemctl restart hotgauged) and keep their "
            "running "
            "values: {}",
            restart);
    return {};
}

// Test hook for the watchdog (docs/operations.md): HOTGAUGE_TEST_STALL=STAGE:AFTER_MS:FOR_MS
// makes one stage stop taking work, as a stuck one would. Unset in production.
std::function<void(pipeline::Pipeline&)> testStallHook() {
    const char* v = std::getenv("HOTGAUGE_TEST_STALL");
    if (!v || !*v) return {};
    char stage[32] = {};
    int afterMs = 0, forMs = 0;
    if (std::sscanf(v, "%31[a-z-]:%d:%d", stage, &afterMs, &forMs) != 3) return {};
    int thread = -1;
    for (int t = 0; t < pipeline::kThreadCount; ++t)
        if (std::string(pipeline::threadName(t)) == stage) thread = t;
    if (thread < 0) return {};
    const std::int64_t at = monoNowNs() + afterMs * 1'000'000LL;
    auto done = std::make_shared<bool>(false);
    return [=](pipeline::Pipeline& p) {
        if (*done || monoNowNs() < at) return;
        *done = true;
        io::moduleLogger("daemon")->warn("test hook: stalling the {} stage for {} ms", stage, forMs);
        p.injectStall(static_cast<pipeline::StageThread>(thread), forMs);
    };
}

}  // namespace

int main(int argc, char** argv) {
    // Before anything opens a descriptor or a thread starts (io/process_setup.h).
    (void)io::openDevNullOnClosedStdFds();
    io::ignoreSigpipe();
    std::string configPath, calibrationPath, replayDir, pace, logLevel, csvPath, modbusBind;
    bool loop = false;
    cli::ArgParser ap(
        "",
        "--config FILE [--calibration FILE] [--replay DIR [--loop] [--pace recorded|max]] [--log-level "
        "LEVEL]",
        "The hotgauge measuring daemon: takes frame pairs from two cameras, measures the bar's diameter\n"
        "in each and publishes it. The config (hotgauge check-config FILE validates it) says where the\n"
        "frames come from (source.camera_mode: v4l2, replay or synthetic) and everything else; the\n"
        "options below override it for the usual cases. Without --config: the embedded default, the\n"
        "synthetic station rendered live, calibrated from its own rendered checkerboard shots.\n"
        "Stops on SIGTERM or SIGINT; a replay played once stops at its end.",
        cli::exitCodesHelp(), "hotgauged");
    ap.version(std::string("hotgauged ") + HOTGAUGE_VERSION);
    ap.text("--config", "FILE", &configPath, "the configuration (default: the embedded defaults)");
    ap.text("--calibration", "FILE", &calibrationPath,
            "station calibration (overrides station.calibration_file)");
    ap.text("--replay", "DIR", &replayDir, "replay this recording instead of the configured cameras");
    ap.flag("--loop", &loop, "with --replay: start again at the end (source.replay_loop_mode loop)");
    ap.text("--pace", "recorded|max", &pace,
            "with --replay: at its timestamps, or every pair as fast as measured");
    ap.text("--log-level", "LEVEL", &logLevel,
            "trace, debug, info, warn, error, critical or off (overrides logging.level)");
    ap.text("--csv", "FILE", &csvPath,
            "append every measurement to this CSV (overrides output.csv_file; a new file gets the "
            "header, a file with another header is refused: exit 73)");
    ap.text("--modbus-bind", "ADDR:PORT", &modbusBind,
            "serve the registers here (overrides plc.listen_address; default 127.0.0.1:1502)");
    pipeline::tuneAllocatorForSteadyState();
    std::vector<std::string> args(argv + 1, argv + argc);
    if (const int rc = ap.parse(args); rc >= 0) return rc;
    if (!pace.empty() && pace != "recorded" && pace != "max")
        return ap.fail(cli::kExitUsage, "--pace must be recorded or max, not '" + io::printable(pace) + "'");

    service::ServiceNotifier notifier;  // before any thread: it reads the environment once
    const config::ConfigResult loaded = config::loadConfigOrDefaults(configPath);
    if (!loaded.ok()) return ap.fail(cli::kExitConfig, io::printable(loaded.error));
    // The command line wins over the file, at start and at every reload.
    auto withOverrides = [&](config::Config c) {
        if (!calibrationPath.empty()) c.station.calibrationFile = calibrationPath;
        if (!replayDir.empty()) c.source.mode = "replay", c.source.replayDir = replayDir;
        if (loop) c.source.replayLoop = "loop";
        if (!pace.empty()) c.source.replayPace = pace;
        if (!logLevel.empty()) c.logging.level = logLevel;
        if (!csvPath.empty()) c.output.csvFile = csvPath;
        if (!modbusBind.empty()) c.plc.listenAddress = modbusBind;
        return c;
    };
    config::Config cfg = withOverrides(*loaded.config);
    std::string modbusHost;
    int modbusPort = 0;
    if (!cfg.plc.listenAddress.empty() && !splitHostPort(cfg.plc.listenAddress, modbusHost, modbusPort))
        return ap.fail(cli::kExitUsage,
                       "--modbus-bind must be ADDR:PORT, not '" + io::printable(cfg.plc.listenAddress) + "'");
    if (!io::setLogLevel(cfg.logging.level))
        return ap.fail(cli::kExitUsage,
                       "--log-level: '" + io::printable(cfg.logging.level) + "' is not a level");
    auto log = io::moduleLogger("daemon");
    setAssertionLinePrefix(io::errorLinePrefix());  // a bug's last line reaches the journal as an error
    if (!notifier.setupError().empty()) log->warn("{}", notifier.setupError());

    // Signals are taken by this thread alone (sigtimedwait below): blocked before any other starts.
    sigset_t signals;
    sigemptyset(&signals);
    sigaddset(&signals, SIGTERM);
    sigaddset(&signals, SIGINT);
    sigaddset(&signals, SIGHUP);
    pthread_sigmask(SIG_BLOCK, &signals, nullptr);

    // ---- the state dir (before the long start-up steps: a setpoint the PLC writes must be kept)
    const std::string stateDir = stateDirOf(cfg);
    const std::string setpointsPath = stateDir + "/setpoints.yaml";
    bool setpointsKept = true;
    if (std::string err = prepareStateDir(cfg, stateDir, setpointsPath, setpointsKept, *log); !err.empty())
        return ap.fail(cli::kExitCantCreat, err);

    // ---- calibration
    calib::StationCalibration calibration;
    if (!cfg.station.calibrationFile.empty()) {
        // Missing: named by the command line 66, by the config 78 (a restart will not bring it);
        // there but unreadable or corrupt: 65.
        const int missing = calibrationPath.empty() ? cli::kExitConfig : cli::kExitNoInput;
        if (!std::filesystem::exists(cfg.station.calibrationFile))
            return ap.fail(
                missing, cfg.station.calibrationFile + ": no such calibration file (" +
                             (calibrationPath.empty() ? "station.calibration_file" : "--calibration") + ")");
        const config::CalibrationResult cal = config::loadCalibrationFile(cfg.station.calibrationFile);
        if (!cal.ok()) return ap.fail(cli::kExitDataErr, cal.error);
        calibration = *cal.calibration;
        log->info("calibration {}", cfg.station.calibrationFile);
    } else if (cfg.source.mode == "synthetic") {
        log->info(
            "calibrating the synthetic station from its rendered checkerboard shots (give "
            "station.calibration_file to skip this)");
        (void)notifier.status("starting: calibrating the synthetic station");
        (void)notifier.extendTimeout(120'000'000);
        synth::Renderer renderer(cfg.synthetic);
        const calib::ShotCalibration sc = synth::calibrateRenderedStation(renderer);
        if (!sc.ok()) return ap.fail(cli::kExitFailure, "calibrating the synthetic station: " + sc.error);
        calibration = sc.calibration;
        log->info("synthetic station calibrated");
    } else {
        return ap.fail(cli::kExitConfig,
                       "no calibration: give station.calibration_file or --calibration FILE");
    }

    // ---- sources
    std::array<io::FrameSourcePtr, 2> sources;
    if (cfg.source.mode == "replay") {
        io::ReplayOptions ro;
        ro.dir = cfg.source.replayDir;
        ro.loop = cfg.source.replayLoop == "loop";
        ro.maxPace = cfg.source.replayPace == "max";
        ro.preload = cfg.source.replayDecode == "preload";
        if (ro.preload) log->info("decoding the recording {} into memory", ro.dir);
        if (!std::filesystem::exists(ro.dir))
            return ap.fail(replayDir.empty() ? cli::kExitConfig : cli::kExitNoInput,
                           ro.dir + ": no such recording folder (" +
                               (replayDir.empty() ? "source.replay_dir" : "--replay") + ")");
        if (std::string err = io::openReplay(ro, sources[0], sources[1]); !err.empty())
            return ap.fail(cli::kExitDataErr, err);
    } else if (cfg.source.mode == "synthetic") {
        io::makeSyntheticSources(cfg.synthetic, sources[0], sources[1]);
    } else {
        for (Side side : {Side::Left, Side::Right})
            sources[static_cast<size_t>(sideIndex(side))] =
                io::makeV4l2Source(v4l2Settings(cfg.camera(side), side));
    }
    for (int k = 0; k < 2; ++k) {
        const cv::Size want = calibration.camera(k == 0 ? Side::Left : Side::Right).intrinsics.imageSize;
        const cv::Size got = sources[static_cast<size_t>(k)]->format().size;
        if (want != got)
            return ap.fail(cli::kExitConfig,
                           sources[static_cast<size_t>(k)]->name() + " gives " + std::to_string(got.width) +
                               "x" + std::to_string(got.height) + " frames but the calibration is for " +
                               std::to_string(want.width) + "x" + std::to_string(want.height) +
                               " (wrong calibration file?)");
    }

    // ---- the PLC interface: registers, setpoints, the server
    io::RegisterTable table(pipeline::reg::kTableSize);
    pipeline::PlcOptions plcOptions;
    plcOptions.wordOrder = *io::parseWordOrder(cfg.plc.wordOrder);
    plcOptions.alarms = {cfg.tolerance.debounceCount, cfg.tolerance.hysteresisFraction,
                         cfg.tolerance.latch == "latched"};
    plcOptions.bars = {cfg.barStatistics.startCount, cfg.barStatistics.endCount,
                       cfg.barStatistics.headExclusionS, cfg.barStatistics.tailExclusionS};
    plcOptions.simulatedInput = cfg.source.mode != "v4l2";
    plcOptions.setpointsKept = setpointsKept;
    if (setpointsKept)
        plcOptions.persist = [setpointsPath](const Setpoints& sp) {
            return io::writeFileAtomically(setpointsPath, config::renderSetpointsYaml(sp));
        };
    // Read also when the dir cannot be written (a read-only mount may still hold the last ones).
    const InitialSetpoints initial = initialSetpoints(cfg, setpointsPath, *log);
    pipeline::PlcInterface plc(table, plcOptions, initial.values, initial.fromPlc);
    io::ModbusServerOptions mo;
    mo.bindAddress = modbusHost;
    mo.port = modbusPort;
    mo.unitId = cfg.plc.unitId;
    mo.maxClients = cfg.plc.maxClients;
    mo.idleTimeoutMs = static_cast<int>(cfg.plc.idleTimeoutS * 1000);
    io::ModbusServer server(table, mo);
    if (!cfg.plc.listenAddress.empty()) {
        // The server logs each client at debug (a few lines a second at most) and a summary of the
        // connections at info every 10 s: a connection storm cannot flood the journal.
        if (std::string err = server.start(); !err.empty()) return ap.fail(cli::kExitFailure, err);
        log->info("serving the registers on {} (unit {}, word order {})", cfg.plc.listenAddress,
                  cfg.plc.unitId, cfg.plc.wordOrder);
    }
    plc.startHeartbeat();
    // Client push mode: the measurement block written to a PLC's holding registers.
    std::unique_ptr<io::ModbusPusher> pusher;
    if (!cfg.plc.pushAddress.empty()) {
        io::ModbusPushOptions po;
        if (!splitHostPort(cfg.plc.pushAddress, po.host, po.port))
            return ap.fail(cli::kExitConfig,
                           "plc.push_address must be HOST:PORT, not '" + cfg.plc.pushAddress + "'");
        po.unitId = cfg.plc.pushUnitId;
        po.sourceStart = 0;
        po.count = pipeline::reg::kMeasurementBlock;
        po.targetStart = static_cast<std::uint16_t>(cfg.plc.pushFirstRegister);
        po.periodMs = static_cast<int>(cfg.plc.pushPeriodMs);
        pusher = std::make_unique<io::ModbusPusher>(table, po);
        pusher->start();
        log->info(
            "writing the measurement block to the PLC at {} (unit {}, from register {}) every {:.0f} ms",
            cfg.plc.pushAddress, cfg.plc.pushUnitId, cfg.plc.pushFirstRegister, cfg.plc.pushPeriodMs);
    }

    // ---- sinks, engine, pipeline
    pipeline::LatestMeasurement latest;
    pipeline::CsvFileSink csv;
    std::vector<pipeline::MeasurementSink*> sinks{&latest, &plc};
    const pipeline::CsvFileSink* csvSink = nullptr;  // null: no CSV configured
    if (!cfg.output.csvFile.empty()) {
        io::CsvAppenderOptions co;
        co.maxBytes = static_cast<std::int64_t>(cfg.output.csvMaxMb * 1e6);
        co.keepCount = cfg.output.csvKeepCount;
        if (std::string err = csv.open(cfg.output.csvFile, co); !err.empty())
            return ap.fail(cli::kExitCantCreat, err);
        sinks.push_back(&csv);
        csvSink = &csv;
    }
    cli::EngineResult built = cli::makeEngine(cfg, calibration);
    if (!built.engine) return ap.fail(built.exitCode, built.error);
    std::shared_ptr<const measure::MeasurementEngine> engine = std::move(built.engine);
    // From here the stages are the threads: OpenCV's own pool would only compete with them for
    // the same cores (its parallel loops then run inline on the calling stage).
    cv::setNumThreads(1);
    pipeline::PipelineOptions po;
    po.pairToleranceNs = static_cast<std::int64_t>(cfg.pairing.toleranceMs * 1e6);
    po.maxPairWaitNs = static_cast<std::int64_t>(cfg.pairing.maxWaitMs * 1e6);
    pipeline::Pipeline pipe(engine, std::move(sources), po, sinks);
    log->info("hotgauged {} measuring ({} cameras)", HOTGAUGE_VERSION, cfg.source.mode);
    pipe.start();
    const auto stallHook = testStallHook();

    // ---- ready: the registers are served; wait (bounded) for both cameras to deliver.
    const std::int64_t t0 = monoNowNs();
    for (;;) {
        const pipeline::PipelineStats st = pipe.stats();
        if (st.camera[0].frames > 0 && st.camera[1].frames > 0) break;
        if (monoNowNs() - t0 > static_cast<std::int64_t>(cfg.service.cameraWaitS * 1e9)) {
            log->warn(
                "after {:.0f} s not both cameras deliver frames (left {}, right {}): running degraded until "
                "they do",
                cfg.service.cameraWaitS, st.camera[0].up ? "up" : "down", st.camera[1].up ? "up" : "down");
            break;
        }
        siginfo_t info{};
        const timespec wait{0, 50'000'000};
        const int sig = sigtimedwait(&signals, &info, &wait);
        if (sig == SIGTERM || sig == SIGINT) {
            (void)notifier.stopping("stopping before ready");
            pipe.stop();
            return cli::kExitOk;
        }
        if (pipe.finished()) break;
    }
    std::vector<std::string> names;
    for (int t = 0; t < pipeline::kThreadCount; ++t) names.emplace_back(pipeline::threadName(t));
    service::WatchdogMonitor watchdog(notifier.watchdogPeriodUs(), names);
    (void)watchdog.update(pipe.beats(), monoNowNs());
    if (!notifier.ready(statusText(pipe.stats(), latest.latest(), plc.alarms(), csvSink)))
        log->warn("READY=1 could not be sent: {}", notifier.lastError());
    log->info("ready{}", watchdog.enabled()
                             ? fmt::format(" (watchdog every {:.1f} s)", watchdog.periodUs() * 1e-6)
                             : "");

    std::int64_t lastSummaryNs = monoNowNs(), lastStatusNs = 0;
    bool notifyFailed = false;
    for (;;) {
        // Wake for the next watchdog ping in time (gaps stay within half a period plus a tick).
        std::int64_t waitNs = 200'000'000;
        if (const std::int64_t due = watchdog.nextPingDueMonoNs(); due > 0)
            waitNs = std::clamp<std::int64_t>(due - monoNowNs(), 1'000'000, waitNs);
        const timespec tick{0, static_cast<long>(waitNs)};
        siginfo_t info{};
        const int sig = sigtimedwait(&signals, &info, &tick);
        if (sig == SIGTERM || sig == SIGINT) {
            log->info("{}: stopping", sig == SIGTERM ? "SIGTERM" : "SIGINT");
            (void)notifier.stopping(std::string(sig == SIGTERM ? "SIGTERM" : "SIGINT") + ": stopping");
            break;
        }
        if (sig == SIGHUP) {
            (void)notifier.reloading("reloading " +
                                     (configPath.empty() ? std::string("(no file)") : configPath));
            const std::string why =
                reloadConfig(configPath, withOverrides, cfg, calibration, pipe, plc, *log);
            if (why.empty()) {
                (void)notifier.ready(statusText(pipe.stats(), latest.latest(), plc.alarms(), csvSink));
            } else {
                log->error("reload refused, the running config stays: {}", io::printable(why));
                (void)notifier.ready(service::statusLine("reload refused: " + io::printable(why)));
                lastStatusNs = monoNowNs();  // the refusal stays visible until the next status
            }
        }
        if (stallHook) stallHook(pipe);
        if (pipe.finished()) {
            log->info("the replay has been measured to its end");
            (void)notifier.stopping("the replay has been measured to its end");
            break;
        }
        const std::int64_t now = monoNowNs();
        const pipeline::PipelineStats st = pipe.stats();
        plc.health(st, serviceHealth(server, csvSink));
        const service::WatchdogVerdict v = watchdog.update(pipe.beats(), now);
        if (v.ping && !notifier.watchdog() && !notifyFailed) {
            notifyFailed = true;
            log->error("WATCHDOG=1 could not be sent: {}", notifier.lastError());
        }
        if (v.stallChanged) {
            if (v.stalled)
                log->error("{}: the watchdog is no longer fed, systemd will restart the service",
                           watchdog.describeStall());
            else
                log->info("every stage is turning again");
            (void)notifier.status(v.stalled ? service::statusLine("STALLED: " + watchdog.describeStall())
                                            : statusText(st, latest.latest(), plc.alarms(), csvSink));
            lastStatusNs = now;
        }
        if (!v.stalled && now - lastStatusNs >= 2'000'000'000) {
            (void)notifier.status(statusText(st, latest.latest(), plc.alarms(), csvSink));
            lastStatusNs = now;
        }
        if (now - lastSummaryNs >= kSummaryPeriodS * 1'000'000'000LL) {
            lastSummaryNs = now;
            std::string line = summaryLine(st, latest.latest(), plc.alarms()) + csvTrouble(csvSink);
            if (pusher)
                line += pusher->reachable()
                            ? fmt::format("; PLC push ok ({} writes)", pusher->writes())
                            : fmt::format("; PLC push UNREACHABLE ({} failures)", pusher->failures());
            log->info("{}", line);
        }
    }
    pipe.stop();
    plc.stopHeartbeat();
    if (pusher) pusher->stop();
    server.stop();
    log->info("stopped: {}{}", summaryLine(pipe.stats(), latest.latest(), plc.alarms()), csvTrouble(csvSink));
    return cli::kExitOk;
}
