// hotgauged as a service: its parts started in a fixed order (state dir, calibration, cameras, the
// PLC interface and its servers, the CSV, the engine and the pipeline), run until a signal or the
// end of a replay, and stopped in the reverse order.
//
// Thread-bound: one thread (the daemon's main thread, which alone takes the signals) calls every
// member; the parts it starts run their own threads (docs/architecture.md).
#pragma once

#include <signal.h>

#include <array>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "config/config.h"
#include "core/calibration.h"
#include "core/error.h"
#include "daemon/sd_notify.h"
#include "io/frame_source.h"
#include "io/modbus_client.h"
#include "io/modbus_server.h"
#include "io/modbus_table.h"
#include "pipeline/pipeline.h"
#include "pipeline/plc_interface.h"
#include "pipeline/sinks.h"

namespace spdlog {
class logger;
}

namespace hotgauge::daemon {

// What the command line says over the config file: it wins at start and at every reload.
struct Overrides {
    std::string configPath;  // the file reloads re-read; empty: the embedded defaults
    std::string calibrationPath, replayDir, pace, logLevel, csvPath, modbusBind;
    bool loop = false;
    [[nodiscard]] config::Config apply(config::Config c) const;
};

class Service {
  public:
    Service(config::Config config, Overrides overrides, service::ServiceNotifier& notifier);
    ~Service();
    Service(const Service&) = delete;
    Service& operator=(const Service&) = delete;

    // Every part in order; the first that cannot start ends it (what has started is stopped by stop()),
    // its error's kind giving the exit code (cli::exitCode).
    [[nodiscard]] std::optional<Error> start();
    // Until SIGTERM or SIGINT (or a replay measured to its end), the signals blocked by the caller;
    // SIGHUP reloads. Feeds the watchdog, the health registers, STATUS= and the summary. The exit code.
    [[nodiscard]] int run(const sigset_t& signals);
    // The parts in the reverse order of start. Idempotent.
    void stop();

  private:
    [[nodiscard]] std::optional<Error> prepareStateDir();
    [[nodiscard]] std::optional<Error> loadCalibration();
    [[nodiscard]] std::optional<Error> openSources();
    [[nodiscard]] std::optional<Error> startPlc();
    [[nodiscard]] std::optional<Error> openCsv();
    [[nodiscard]] std::optional<Error> startPipeline();
    // Bounded: until both cameras deliver, the wait runs out, or a stop signal (false: stop now).
    [[nodiscard]] bool waitForCameras(const sigset_t& signals);
    // SIGHUP: "" or why the new file was refused (the running config stays).
    [[nodiscard]] std::string reload();
    void logReload(const std::vector<std::string>& changed, bool plcHolds) const;
    [[nodiscard]] std::string status(const pipeline::PipelineStats& s) const;
    [[nodiscard]] std::string summary(const pipeline::PipelineStats& s) const;
    [[nodiscard]] pipeline::ServiceHealth serviceHealth() const;

    config::Config cfg_;
    Overrides overrides_;
    service::ServiceNotifier& notifier_;
    std::shared_ptr<spdlog::logger> log_;
    std::string stateDir_, setpointsPath_;
    bool setpointsKept_ = true;
    calib::StationCalibration calibration_;
    std::array<io::FrameSourcePtr, 2> sources_;
    io::RegisterTable table_;
    std::unique_ptr<pipeline::PlcInterface> plc_;
    std::unique_ptr<io::ModbusServer> server_;
    std::unique_ptr<io::ModbusPusher> pusher_;
    pipeline::LatestMeasurement latest_;
    pipeline::CsvFileSink csv_;
    bool csvOpen_ = false;
    std::unique_ptr<pipeline::Pipeline> pipe_;
    std::function<void(pipeline::Pipeline&)> stallHook_;
};

}  // namespace hotgauge::daemon
