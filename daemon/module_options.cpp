// Config -> module options, one function per module.
#include "daemon/module_options.h"

#include <cstdlib>

#include "io/modbus_words.h"

namespace hotgauge::daemon {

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

io::V4l2Settings toV4l2Settings(const config::Config& config, Side side) {
    const config::CameraConfig& c = config.camera(side);
    io::V4l2Settings v;
    v.devicePath = c.devicePath;
    v.side = side;
    v.widthPx = c.widthPx;
    v.heightPx = c.heightPx;
    v.pixelFormat = config::choiceName(c.pixelFormat);
    v.frameRateHz = c.frameRateHz;
    v.exposure100us = c.exposureUs > 0 ? static_cast<int>(c.exposureUs / 100.0 + 0.5) : -1;
    v.gain = c.gain;
    v.bufferCount = c.bufferCount;
    return v;
}

io::ReplayOptions toReplayOptions(const config::Config& c) {
    io::ReplayOptions ro;
    ro.dir = c.source.replayDir;
    ro.loop = c.source.replayLoop == config::ReplayLoop::Loop;
    ro.maxPace = c.source.replayPace == config::ReplayPace::Max;
    ro.preload = c.source.replayDecode == config::ReplayDecode::Preload;
    return ro;
}

pipeline::PipelineOptions toPipelineOptions(const config::Config& c) {
    pipeline::PipelineOptions po;
    po.pairToleranceNs = static_cast<std::int64_t>(c.pairing.toleranceMs * 1e6);
    po.maxPairWaitNs = static_cast<std::int64_t>(c.pairing.maxWaitMs * 1e6);
    return po;
}

io::CsvAppenderOptions toCsvOptions(const config::Config& c) {
    io::CsvAppenderOptions co;
    co.maxBytes = static_cast<std::int64_t>(c.output.csvMaxMb * 1e6);
    co.keepCount = c.output.csvKeepCount;
    return co;
}

pipeline::AlarmOptions toAlarmOptions(const config::Config& c) {
    return {c.tolerance.debounceCount, c.tolerance.hysteresisFraction,
            c.tolerance.latch == config::AlarmLatch::Latched};
}

pipeline::BarStatisticsOptions toBarOptions(const config::Config& c) {
    return {c.barStatistics.startCount, c.barStatistics.endCount, c.barStatistics.headExclusionS,
            c.barStatistics.tailExclusionS};
}

pipeline::PlcOptions toPlcOptions(const config::Config& c) {
    pipeline::PlcOptions o;
    o.wordOrder = c.plc.wordOrder;
    o.alarms = toAlarmOptions(c);
    o.bars = toBarOptions(c);
    o.sigmaRule = c.tolerance.sigmaRule == config::SigmaRule::On;
    o.simulatedInput = c.source.mode != config::CameraMode::V4l2;
    return o;
}

io::ModbusServerOptions toModbusServerOptions(const config::Config& c) {
    io::ModbusServerOptions mo;
    (void)splitHostPort(c.plc.listenAddress, mo.bindAddress, mo.port);
    mo.unitId = c.plc.unitId;
    mo.maxClients = c.plc.maxClients;
    mo.idleTimeoutMs = static_cast<int>(c.plc.idleTimeoutS * 1000);
    return mo;
}

std::string toPushOptions(const config::Config& c, io::ModbusPushOptions& po) {
    if (!splitHostPort(c.plc.pushAddress, po.host, po.port))
        return "plc.push_address must be HOST:PORT, not '" + c.plc.pushAddress + "'";
    po.unitId = c.plc.pushUnitId;
    po.sourceStart = 0;
    po.count = pipeline::reg::kPushedBlock;
    po.targetStart = static_cast<std::uint16_t>(c.plc.pushFirstRegister);
    po.periodMs = static_cast<int>(c.plc.pushPeriodMs);
    return {};
}

Setpoints configSetpoints(const config::Config& c) {
    Setpoints s;
    s.nominalMm = c.tolerance.nominalMm;
    s.toleranceMinusMm = c.tolerance.toleranceMinusMm;
    s.tolerancePlusMm = c.tolerance.tolerancePlusMm;
    s.warningFraction = c.tolerance.warningFraction;
    s.productId = c.tolerance.productId;
    return s;
}

std::string stateDirOf(const config::Config& c) {
    if (!c.station.stateDir.empty()) return c.station.stateDir;
    // systemd's StateDirectory= sets this (possibly a colon-separated list: the first is ours).
    if (const char* sd = std::getenv("STATE_DIRECTORY"); sd && *sd) {
        const std::string v = sd;
        return v.substr(0, v.find(':'));
    }
    return "/var/lib/hotgauge";
}

}  // namespace hotgauge::daemon
