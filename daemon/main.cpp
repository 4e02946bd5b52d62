// hotgauged: the measuring daemon. Two cameras (V4L2, a replayed recording or the synthetic
// station), the measuring pipeline, the measurements published as they come. This file reads the
// command line and the config; daemon/service.h is the service itself.
#include <pthread.h>

#include <csignal>
#include <string>
#include <vector>

#include "common/args.h"
#include "common/exit_codes.h"
#include "config/config.h"
#include "core/check.h"
#include "daemon/module_options.h"
#include "daemon/sd_notify.h"
#include "daemon/service.h"
#include "io/log.h"
#include "io/printable.h"
#include "io/process_setup.h"
#include "pipeline/memory.h"

using namespace hotgauge;

int main(int argc, char** argv) {
    // Before anything opens a descriptor or a thread starts (io/process_setup.h).
    (void)io::openDevNullOnClosedStdFds();
    io::ignoreSigpipe();
    daemon::Overrides o;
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
    ap.text("--config", "FILE", &o.configPath, "the configuration (default: the embedded defaults)");
    ap.text("--calibration", "FILE", &o.calibrationPath,
            "station calibration (overrides station.calibration_file)");
    ap.text("--replay", "DIR", &o.replayDir, "replay this recording instead of the configured cameras");
    ap.flag("--loop", &o.loop, "with --replay: start again at the end (source.replay_loop_mode loop)");
    ap.text("--pace", "recorded|max", &o.pace,
            "with --replay: at its timestamps, or every pair as fast as measured");
    ap.text("--log-level", "LEVEL", &o.logLevel,
            "trace, debug, info, warn, error, critical or off (overrides logging.level)");
    ap.text("--csv", "FILE", &o.csvPath,
            "append every measurement to this CSV (overrides output.csv_file; a new file gets the "
            "header, a file with another header is refused: exit 73)");
    ap.text("--modbus-bind", "ADDR:PORT", &o.modbusBind,
            "serve the registers here (overrides plc.listen_address; default 127.0.0.1:1502)");
    pipeline::tuneAllocatorForSteadyState();
    std::vector<std::string> args(argv + 1, argv + argc);
    if (const int rc = ap.parse(args); rc >= 0) return rc;
    if (!o.pace.empty() && !config::parseChoice<config::ReplayPace>(o.pace))
        return ap.fail(cli::kExitUsage,
                       "--pace must be recorded or max, not '" + io::printable(o.pace) + "'");

    service::ServiceNotifier notifier;  // before any thread: it reads the environment once
    const config::ConfigResult loaded = config::loadConfigOrDefaults(o.configPath);
    if (!loaded.ok()) return ap.fail(cli::kExitConfig, io::printable(loaded.error));
    // The command line wins over the file, at start and at every reload.
    config::Config cfg = o.apply(*loaded.config);
    std::string modbusHost;
    int modbusPort = 0;
    if (!cfg.plc.listenAddress.empty() &&
        !daemon::splitHostPort(cfg.plc.listenAddress, modbusHost, modbusPort))
        return ap.fail(cli::kExitUsage,
                       "--modbus-bind must be ADDR:PORT, not '" + io::printable(cfg.plc.listenAddress) + "'");
    if (!o.logLevel.empty() && !config::parseChoice<config::LogLevel>(o.logLevel))
        return ap.fail(cli::kExitUsage, "--log-level: '" + io::printable(o.logLevel) + "' is not a level");
    (void)io::setLogLevel(config::choiceName(cfg.logging.level));  // each LogLevel name is spdlog's
    auto log = io::moduleLogger("daemon");
    setAssertionLinePrefix(io::errorLinePrefix());  // a bug's last line reaches the journal as an error
    if (!notifier.setupError().empty()) log->warn("{}", notifier.setupError());

    // Signals are taken by this thread alone (sigtimedwait in Service::run): blocked before any
    // other thread starts.
    sigset_t signals;
    sigemptyset(&signals);
    sigaddset(&signals, SIGTERM);
    sigaddset(&signals, SIGINT);
    sigaddset(&signals, SIGHUP);
    pthread_sigmask(SIG_BLOCK, &signals, nullptr);

    daemon::Service service(std::move(cfg), o, notifier);
    if (const std::optional<Error> e = service.start()) return ap.fail(*e);
    return service.run(signals);
}
