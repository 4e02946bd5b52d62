// The service's parts, started in order, run, reloaded and stopped in the reverse order.
#include "daemon/service.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <opencv2/core.hpp>

#include "common/engine.h"
#include "common/exit_codes.h"
#include "config/calibration_file.h"
#include "config/setpoints_file.h"
#include "core/synth/rendered_calibration.h"
#include "daemon/module_options.h"
#include "daemon/watchdog.h"
#include "io/atomic_file.h"
#include "io/log.h"
#include "io/mono_clock.h"
#include "io/printable.h"
#include "io/synthetic_source.h"
#include "pipeline/memory.h"

namespace hotgauge::daemon {

namespace {

using io::monoNowNs;

constexpr int kSummaryPeriodS = 10;
constexpr int kBadFilesKept = 10;  // damaged setpoints files kept aside (setpoints.yaml.bad.N, the newest)

// One camera in the summary: every way a frame can miss being measured, so none is lost unseen.
std::string cameraFigures(const pipeline::CameraHealth& c) {
    return fmt::format("{} ({} dropped, {} unpaired, {} bad frames)", c.up ? "up" : "DOWN", c.dropped,
                       c.unpaired, c.errorFrames);
}

std::string alarmWords(const pipeline::AlarmState& alarms) {
    std::string a;
    if (alarms.active & pipeline::kUnder) a += " UNDER";
    if (alarms.active & pipeline::kOver) a += " OVER";
    if (alarms.active & pipeline::kWarning) a += " WARNING";
    return a.empty() ? " none" : a;
}

// The CSV's trouble for the status and the summary ("" when every row was written).
std::string csvTrouble(const pipeline::CsvFileSink* csv) {
    if (!csv || csv->rowsNotWritten() == 0) return {};
    return fmt::format("; CSV {}{} rows not written", csv->writing() ? "" : "NOT WRITING, ",
                       csv->rowsNotWritten());
}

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

bool isSetpointDefault(const std::string& key) {
    for (const char* d :
         {"tolerance.nominal_mm", "tolerance.tolerance_minus_mm", "tolerance.tolerance_plus_mm",
          "tolerance.warning_fraction", "tolerance.product_id"})
        if (key == d) return true;
    return false;
}

// What a reload can change while running: the measurement, the alarm and bar rules, the
// tolerance defaults, the log level, the service's own waits. One table: the key prefixes a
// reload applies and how each section is taken over.
struct LiveSection {
    const char* prefix;
    void (*takeOver)(config::Config& running, const config::Config& next);
};
constexpr LiveSection kLiveSections[] = {
    {"measurement.", [](config::Config& r, const config::Config& n) { r.measurement = n.measurement; }},
    {"tolerance.", [](config::Config& r, const config::Config& n) { r.tolerance = n.tolerance; }},
    {"bar_statistics.",
     [](config::Config& r, const config::Config& n) { r.barStatistics = n.barStatistics; }},
    {"logging.", [](config::Config& r, const config::Config& n) { r.logging = n.logging; }},
};

bool isLive(const std::string& key) {
    return std::any_of(std::begin(kLiveSections), std::end(kLiveSections),
                       [&](const LiveSection& s) { return key.rfind(s.prefix, 0) == 0; });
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

config::Config Overrides::apply(config::Config c) const {
    if (!calibrationPath.empty()) c.station.calibrationFile = calibrationPath;
    if (!replayDir.empty()) c.source.mode = config::CameraMode::Replay, c.source.replayDir = replayDir;
    if (loop) c.source.replayLoop = config::ReplayLoop::Loop;
    // main() refuses a --pace or --log-level that is not one of the names.
    if (const auto p = config::parseChoice<config::ReplayPace>(pace)) c.source.replayPace = *p;
    if (const auto l = config::parseChoice<config::LogLevel>(logLevel)) c.logging.level = *l;
    if (!csvPath.empty()) c.output.csvFile = csvPath;
    if (!modbusBind.empty()) c.plc.listenAddress = modbusBind;
    return c;
}

Service::Service(config::Config config, Overrides overrides, service::ServiceNotifier& notifier)
    : cfg_(std::move(config)),
      overrides_(std::move(overrides)),
      notifier_(notifier),
      log_(io::moduleLogger("daemon")),
      table_(pipeline::reg::kTableSize) {}

Service::~Service() { stop(); }

std::optional<Error> Service::start() {
    for (std::optional<Error> (Service::*step)() :
         {&Service::prepareStateDir, &Service::loadCalibration, &Service::openSources, &Service::startPlc,
          &Service::openCsv, &Service::startPipeline})
        if (std::optional<Error> e = (this->*step)()) return e;
    return {};
}

void Service::stop() {
    if (pipe_) pipe_->stop();
    if (plc_) plc_->stopHeartbeat();
    if (pusher_) pusher_->stop();
    if (server_) server_->stop();
}

// Before the long steps: a setpoint the PLC writes must be kept. Optional mode starts without.
std::optional<Error> Service::prepareStateDir() {
    stateDir_ = stateDirOf(cfg_);
    setpointsPath_ = stateDir_ + "/setpoints.yaml";
    if (std::string err = io::checkWritableDirectory(stateDir_); !err.empty()) {
        if (cfg_.station.stateDirMode == config::StateDirMode::Required)
            return Error{ErrorKind::CantCreate,
                         "the state dir for the PLC's setpoints: " + io::printable(err) +
                             " (station.state_dir_mode: optional runs without keeping them)"};
        setpointsKept_ = false;
        log_->warn(
            "the state dir is not usable: {}; the PLC's setpoints apply but are not kept over a restart "
            "(station.state_dir_mode optional; status bit 10 set)",
            io::printable(err));
        return {};
    }
    for (const std::string& f : io::removeStaleTemporaries(setpointsPath_))
        log_->info("removed {}, left by a process stopped while writing it", io::printable(f));
    return {};
}

std::optional<Error> Service::loadCalibration() {
    const std::string& path = cfg_.station.calibrationFile;
    if (!path.empty()) {
        // Missing: named by the command line 66, by the config 78 (a restart will not bring it);
        // there but unreadable or corrupt: 65.
        const bool named = !overrides_.calibrationPath.empty();
        if (!std::filesystem::exists(path))
            return Error{named ? ErrorKind::NoInput : ErrorKind::Config,
                         path + ": no such calibration file (" +
                             (named ? "--calibration" : "station.calibration_file") + ")"};
        const config::CalibrationResult cal = config::loadCalibrationFile(path);
        if (!cal.ok()) return Error{ErrorKind::Data, cal.error};
        calibration_ = *cal.calibration;
        log_->info("calibration {}", path);
        return {};
    }
    if (cfg_.source.mode != config::CameraMode::Synthetic)
        return Error{ErrorKind::Config,
                     "no calibration: give station.calibration_file or --calibration FILE"};
    log_->info(
        "calibrating the synthetic station from its rendered checkerboard shots (give "
        "station.calibration_file to skip this)");
    (void)notifier_.status("starting: calibrating the synthetic station");
    (void)notifier_.extendTimeout(120'000'000);
    synth::Renderer renderer(cfg_.synthetic);
    const calib::ShotCalibration sc = synth::calibrateRenderedStation(renderer);
    if (!sc.ok()) return Error{ErrorKind::Failure, "calibrating the synthetic station: " + sc.error};
    calibration_ = sc.calibration;
    log_->info("synthetic station calibrated");
    return {};
}

std::optional<Error> Service::openSources() {
    if (cfg_.source.mode == config::CameraMode::Replay) {
        const io::ReplayOptions ro = toReplayOptions(cfg_);
        if (ro.preload) log_->info("decoding the recording {} into memory", ro.dir);
        const bool named = !overrides_.replayDir.empty();
        if (!std::filesystem::exists(ro.dir))
            return Error{
                named ? ErrorKind::NoInput : ErrorKind::Config,
                ro.dir + ": no such recording folder (" + (named ? "--replay" : "source.replay_dir") + ")"};
        if (std::string err = io::openReplay(ro, sources_[0], sources_[1]); !err.empty())
            return Error{ErrorKind::Data, err};
    } else if (cfg_.source.mode == config::CameraMode::Synthetic) {
        io::makeSyntheticSources(cfg_.synthetic, sources_[0], sources_[1]);
    } else {
        for (Side side : {Side::Left, Side::Right})
            sources_[static_cast<size_t>(sideIndex(side))] = io::makeV4l2Source(toV4l2Settings(cfg_, side));
    }
    for (Side side : {Side::Left, Side::Right}) {
        const io::FrameSourcePtr& source = sources_[static_cast<size_t>(sideIndex(side))];
        const cv::Size want = calibration_.camera(side).intrinsics.imageSize;
        const cv::Size got = source->format().size;
        if (want != got)
            return Error{ErrorKind::Config, source->name() + " gives " + std::to_string(got.width) + "x" +
                                                std::to_string(got.height) +
                                                " frames but the calibration is for " +
                                                std::to_string(want.width) + "x" +
                                                std::to_string(want.height) + " (wrong calibration file?)"};
    }
    return {};
}

// The register map, the setpoints, the server, the heartbeat and, in push mode, the client.
std::optional<Error> Service::startPlc() {
    pipeline::PlcOptions plcOptions = toPlcOptions(cfg_);
    plcOptions.setpointsKept = setpointsKept_;
    if (setpointsKept_)
        plcOptions.persist = [path = setpointsPath_](const Setpoints& sp) {
            return io::writeFileAtomically(path, config::renderSetpointsYaml(sp));
        };
    // Read also when the dir cannot be written (a read-only mount may still hold the last ones).
    const InitialSetpoints initial = initialSetpoints(cfg_, setpointsPath_, *log_);
    plc_ = std::make_unique<pipeline::PlcInterface>(table_, plcOptions, initial.values, initial.fromPlc);
    server_ = std::make_unique<io::ModbusServer>(table_, toModbusServerOptions(cfg_));
    if (!cfg_.plc.listenAddress.empty()) {
        // The server logs each client at debug (a few lines a second at most) and a summary of the
        // connections at info every 10 s: a connection storm cannot flood the journal.
        if (std::string err = server_->start(); !err.empty()) return Error{ErrorKind::Failure, err};
        log_->info("serving the registers on {} (unit {}, word order {})", cfg_.plc.listenAddress,
                   cfg_.plc.unitId, config::choiceName(cfg_.plc.wordOrder));
    }
    plc_->startHeartbeat();
    if (cfg_.plc.pushAddress.empty()) return {};
    // Client push mode: the measurement block written to a PLC's holding registers.
    io::ModbusPushOptions po;
    if (std::string err = toPushOptions(cfg_, po); !err.empty()) return Error{ErrorKind::Config, err};
    pusher_ = std::make_unique<io::ModbusPusher>(table_, po);
    pusher_->start();
    log_->info("writing the measurement block to the PLC at {} (unit {}, from register {}) every {:.0f} ms",
               cfg_.plc.pushAddress, cfg_.plc.pushUnitId, cfg_.plc.pushFirstRegister, cfg_.plc.pushPeriodMs);
    return {};
}

std::optional<Error> Service::openCsv() {
    if (cfg_.output.csvFile.empty()) return {};
    if (std::string err = csv_.open(cfg_.output.csvFile, toCsvOptions(cfg_)); !err.empty())
        return Error{ErrorKind::CantCreate, err};
    csvOpen_ = true;
    return {};
}

std::optional<Error> Service::startPipeline() {
    cli::EngineResult built = cli::makeEngine(cfg_, calibration_);
    if (!built.engine) return built.error;
    std::vector<pipeline::MeasurementSink*> sinks{&latest_, plc_.get()};
    if (csvOpen_) sinks.push_back(&csv_);
    // From here the stages are the threads: OpenCV's own pool would only compete with them for
    // the same cores (its parallel loops then run inline on the calling stage).
    cv::setNumThreads(1);
    pipe_ = std::make_unique<pipeline::Pipeline>(std::move(built.engine), std::move(sources_),
                                                 toPipelineOptions(cfg_), sinks, plc_.get());
    log_->info("hotgauged {} measuring ({} cameras)", HOTGAUGE_VERSION, config::choiceName(cfg_.source.mode));
    pipe_->start();
    stallHook_ = testStallHook();
    return {};
}

// The registers are served already; ready once both cameras deliver (bounded).
bool Service::waitForCameras(const sigset_t& signals) {
    const std::int64_t t0 = monoNowNs();
    for (;;) {
        const pipeline::PipelineStats st = pipe_->stats();
        if (st.camera[0].frames > 0 && st.camera[1].frames > 0) return true;
        if (monoNowNs() - t0 > static_cast<std::int64_t>(cfg_.service.cameraWaitS * 1e9)) {
            log_->warn(
                "after {:.0f} s not both cameras deliver frames (left {}, right {}): running degraded until "
                "they do",
                cfg_.service.cameraWaitS, st.camera[0].up ? "up" : "down", st.camera[1].up ? "up" : "down");
            return true;
        }
        siginfo_t info{};
        const timespec wait{0, 50'000'000};
        const int sig = sigtimedwait(&signals, &info, &wait);
        if (sig == SIGTERM || sig == SIGINT) return false;
        if (pipe_->finished()) return true;
    }
}

int Service::run(const sigset_t& signals) {
    if (!waitForCameras(signals)) {
        (void)notifier_.stopping("stopping before ready");
        stop();
        return cli::kExitOk;
    }
    std::vector<std::string> names;
    for (int t = 0; t < pipeline::kThreadCount; ++t) names.emplace_back(pipeline::threadName(t));
    service::WatchdogMonitor watchdog(notifier_.watchdogPeriodUs(), names);
    (void)watchdog.update(pipe_->beats(), monoNowNs());
    if (!notifier_.ready(status(pipe_->stats())))
        log_->warn("READY=1 could not be sent: {}", notifier_.lastError());
    log_->info("ready{}", watchdog.enabled()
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
            const std::string name = sig == SIGTERM ? "SIGTERM" : "SIGINT";
            log_->info("{}: stopping", name);
            (void)notifier_.stopping(name + ": stopping");
            break;
        }
        if (sig == SIGHUP) {
            const std::string& path = overrides_.configPath;
            (void)notifier_.reloading("reloading " + (path.empty() ? std::string("(no file)") : path));
            if (const std::string why = reload(); why.empty()) {
                (void)notifier_.ready(status(pipe_->stats()));
            } else {
                log_->error("reload refused, the running config stays: {}", io::printable(why));
                (void)notifier_.ready(service::statusLine("reload refused: " + io::printable(why)));
                lastStatusNs = monoNowNs();  // the refusal stays visible until the next status
            }
        }
        if (stallHook_) stallHook_(*pipe_);
        if (pipe_->finished()) {
            log_->info("the replay has been measured to its end");
            (void)notifier_.stopping("the replay has been measured to its end");
            break;
        }
        const std::int64_t now = monoNowNs();
        const pipeline::PipelineStats st = pipe_->stats();
        plc_->health(st, serviceHealth());
        const service::WatchdogVerdict v = watchdog.update(pipe_->beats(), now);
        if (v.ping && !notifier_.watchdog() && !notifyFailed) {
            notifyFailed = true;
            log_->error("WATCHDOG=1 could not be sent: {}", notifier_.lastError());
        }
        if (v.stallChanged) {
            if (v.stalled)
                log_->error("{}: the watchdog is no longer fed, systemd will restart the service",
                            watchdog.describeStall());
            else
                log_->info("every stage is turning again");
            (void)notifier_.status(v.stalled ? service::statusLine("STALLED: " + watchdog.describeStall())
                                             : status(st));
            lastStatusNs = now;
        }
        if (!v.stalled && now - lastStatusNs >= 2'000'000'000) {
            (void)notifier_.status(status(st));
            lastStatusNs = now;
        }
        if (now - lastSummaryNs >= kSummaryPeriodS * 1'000'000'000LL) {
            lastSummaryNs = now;
            log_->info("{}", summary(st));
        }
    }
    stop();
    log_->info("stopped: {}", summary(pipe_->stats()));
    return cli::kExitOk;
}

// The file re-read and checked completely; what can change live changes between two
// measurements, what needs a restart is named and keeps its running value. The config's
// tolerance setpoints are defaults: they apply while no PLC setpoint is in force, else the PLC's
// stay (and the log says so).
std::string Service::reload() {
    const std::string& path = overrides_.configPath;
    if (path.empty()) return "no --config file to re-read (the embedded defaults are running)";
    const config::ConfigResult r = config::loadConfigFile(path);
    if (!r.ok()) return r.error;
    const config::Config next = overrides_.apply(*r.config);
    const std::vector<std::string> changed = config::changedKeys(cfg_, next);
    if (changed.empty()) {
        log_->info("SIGHUP: {} re-read, nothing changed", io::printable(path));
        return {};
    }
    config::Config effective = cfg_;
    for (const LiveSection& s : kLiveSections) s.takeOver(effective, next);
    // Everything that can refuse the reload first, so that a refused one changes nothing.
    std::shared_ptr<const measure::MeasurementEngine> engine;
    if (std::any_of(changed.begin(), changed.end(),
                    [](const std::string& k) { return k.rfind("measurement.", 0) == 0; })) {
        cli::EngineResult built = cli::makeEngine(effective, calibration_);
        if (!built.engine) return built.error.text;
        engine = std::move(built.engine);
    }
    (void)io::setLogLevel(config::choiceName(effective.logging.level));  // each LogLevel name is spdlog's
    if (engine) pipe_->setEngine(std::move(engine));
    plc_->setRules(toAlarmOptions(effective), toBarOptions(effective),
                   effective.tolerance.sigmaRule == config::SigmaRule::On);
    const bool defaultsChanged = std::any_of(changed.begin(), changed.end(), isSetpointDefault);
    const bool plcHolds = defaultsChanged && plc_->setDefaults(configSetpoints(effective)) ==
                                                 pipeline::DefaultsOutcome::PlcSetpointsInForce;
    cfg_ = effective;
    logReload(changed, plcHolds);
    return {};
}

void Service::logReload(const std::vector<std::string>& changed, bool plcHolds) const {
    const std::string path = io::printable(overrides_.configPath);
    std::string applied, restart, held;
    for (const std::string& k : changed) {
        std::string& list = !isLive(k) ? restart : plcHolds && isSetpointDefault(k) ? held : applied;
        list += list.empty() ? k : ", " + k;
    }
    if (!applied.empty())
        log_->info("SIGHUP: {} re-read; applied from the next measurement: {}", path, applied);
    if (!held.empty()) {
        const Setpoints sp = plc_->setpoints();
        log_->info(
            "SIGHUP: {} re-read; not applied: {}: the PLC's setpoints stay in force (product {}, nominal "
            "{:.3f} mm, -{:.3f}/+{:.3f} mm); the config's tolerance setpoints are defaults until the PLC "
            "writes",
            path, held, sp.productId, sp.nominalMm, sp.toleranceMinusMm, sp.tolerancePlusMm);
    }
    if (!restart.empty())
        log_->warn(
            "SIGHUP: these need a restart to take effect (systemctl restart hotgauged) and keep their "
            "running "
            "values: {}",
            restart);
}

// STATUS= for systemctl status: one line, at most 200 bytes.
std::string Service::status(const pipeline::PipelineStats& s) const {
    const pipeline::PublishedMeasurement last = latest_.latest();
    char d[64];
    if (last.sequence && last.m.valid)
        std::snprintf(d, sizeof d, "%.3f mm", last.m.diameterMm);
    else
        std::snprintf(d, sizeof d, "no valid diameter");
    char buf[256];
    std::snprintf(buf, sizeof buf, "%s; cameras L %s R %s; alarms%s; %.1f pairs/s", d,
                  s.camera[0].up ? "ok" : "DOWN", s.camera[1].up ? "ok" : "DOWN",
                  alarmWords(plc_->alarms()).c_str(), s.pairRateHz);
    return service::statusLine(buf + csvTrouble(csvOpen_ ? &csv_ : nullptr));
}

// The periodic summary line (and the last one at stop).
std::string Service::summary(const pipeline::PipelineStats& s) const {
    const pipeline::PublishedMeasurement last = latest_.latest();
    const pipeline::AlarmState alarms = plc_->alarms();
    char diameter[64] = "no valid diameter";
    if (last.sequence && last.m.valid)
        std::snprintf(diameter, sizeof diameter, "diameter %.3f mm", last.m.diameterMm);
    else if (last.sequence && !last.m.invalidReason.empty())
        std::snprintf(diameter, sizeof diameter, "not valid (%.40s)", last.m.invalidReason.c_str());
    char buf[640];
    std::snprintf(
        buf, sizeof buf,
        "%s; alarms%s (%lld raised); %.1f pairs/s, %lld published (%lld valid); "
        "latency p99 %.1f ms; cameras: left %s, right %s; pairing error p99 %.2f ms; resident %.1f MiB",
        diameter, alarmWords(alarms).c_str(), static_cast<long long>(alarms.raisedCount), s.pairRateHz,
        static_cast<long long>(s.published), static_cast<long long>(s.valid), s.latency.p99Ms,
        cameraFigures(s.camera[0]).c_str(), cameraFigures(s.camera[1]).c_str(), s.pairSkew.p99Ms,
        pipeline::memoryFigures().rss);
    std::string line = buf + csvTrouble(csvOpen_ ? &csv_ : nullptr);
    if (s.stageErrors) line += fmt::format("; {} pairs not measured after an internal error", s.stageErrors);
    if (pusher_)
        line += pusher_->reachable()
                    ? fmt::format("; PLC push ok ({} writes)", pusher_->writes())
                    : fmt::format("; PLC push UNREACHABLE ({} failures)", pusher_->failures());
    return line;
}

// The service's figures for the second health block (registers 50-65).
pipeline::ServiceHealth Service::serviceHealth() const {
    const io::ModbusServerStats m = server_->stats();
    pipeline::ServiceHealth h;
    h.csvRowsNotWritten = csvOpen_ ? csv_.rowsNotWritten() : 0;
    h.refusedWrongUnit = m.wrongUnit;
    h.refusedBadAddress = m.badAddress;
    h.refusedBadFunction = m.badFunction;
    h.refusedBadQuantity = m.badQuantity;
    return h;
}

}  // namespace hotgauge::daemon
