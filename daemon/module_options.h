// The configuration turned into each module's own options: one function per module, used at
// start and on reload alike, so a key is read in one place.
#pragma once

#include <string>

#include "config/config.h"
#include "core/setpoints.h"
#include "io/csv_appender.h"
#include "io/modbus_client.h"
#include "io/modbus_server.h"
#include "io/replay_source.h"
#include "io/v4l2_source.h"
#include "pipeline/pipeline.h"
#include "pipeline/plc_interface.h"
#include "pipeline/tolerance.h"

namespace hotgauge::daemon {

// "ADDR:PORT" (IPv6 in brackets) into its parts; false when it is not one.
[[nodiscard]] bool splitHostPort(const std::string& s, std::string& host, int& port);

[[nodiscard]] io::V4l2Settings toV4l2Settings(const config::Config& c, Side side);
[[nodiscard]] io::ReplayOptions toReplayOptions(const config::Config& c);
[[nodiscard]] pipeline::PipelineOptions toPipelineOptions(const config::Config& c);
[[nodiscard]] io::CsvAppenderOptions toCsvOptions(const config::Config& c);
[[nodiscard]] pipeline::AlarmOptions toAlarmOptions(const config::Config& c);
[[nodiscard]] pipeline::BarStatisticsOptions toBarOptions(const config::Config& c);
// The register map's options but for what the running service decides (persist, setpointsKept).
[[nodiscard]] pipeline::PlcOptions toPlcOptions(const config::Config& c);
// plc.listen_address must be ADDR:PORT (the config's rules and the option parser checked it).
[[nodiscard]] io::ModbusServerOptions toModbusServerOptions(const config::Config& c);
// "" or why plc.push_address is not HOST:PORT.
[[nodiscard]] std::string toPushOptions(const config::Config& c, io::ModbusPushOptions& out);
// The config's tolerance.*: the setpoints until the PLC writes its own.
[[nodiscard]] Setpoints configSetpoints(const config::Config& c);
// station.state_dir, else systemd's $STATE_DIRECTORY (the first of its list), else /var/lib/hotgauge.
[[nodiscard]] std::string stateDirOf(const config::Config& c);

}  // namespace hotgauge::daemon
