// The register map kept from the publications, the heartbeat, and the PLC's setpoint writes.
#include "pipeline/plc_interface.h"

#include <pthread.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <limits>

#include "io/log.h"
#include "io/mono_clock.h"

namespace hotgauge::pipeline {
namespace {

using io::monoNowNs;

// The registers hold float32: the setpoints in force are exactly what the PLC reads back (else
// 0.8 from the config and 0.8f written back by the PLC would differ, and look like a change).
Setpoints asRegistered(Setpoints s) {
    for (double* v : {&s.nominalMm, &s.toleranceMinusMm, &s.tolerancePlusMm, &s.warningFraction})
        *v = static_cast<double>(static_cast<float>(*v));
    return s;
}

const char* alarmName(unsigned bit) {
    return bit == kUnder ? "under-tolerance" : bit == kOver ? "over-tolerance" : "warning-band";
}

}  // namespace

PlcInterface::PlcInterface(io::RegisterTable& table, const PlcOptions& options, const Setpoints& initial,
                           bool fromPlc)
    : table_(table),
      opt_(options),
      setpoints_(asRegistered(initial)),
      alarms_(options.alarms),
      bars_(options.bars),
      plcInForce_(fromPlc) {
    std::lock_guard<std::mutex> lock(mutex_);
    writeMeasurementBlock();
    writeSetpointBlock();
    writeIdentityBlock();
    writeGapRegister(0);
    if (opt_.persist)
        saver_ = std::thread([this] {
            pthread_setname_np(pthread_self(), "hg-setpoints");
            save();
        });
    table_.setWritableDeferrable(
        reg::kSetpoints, reg::kSetpointBlock,
        [this](std::uint16_t start, std::span<const std::uint16_t> words,
               const io::RegisterTable::Done& done) { return onWrite(start, words, done); });
}

PlcInterface::~PlcInterface() {
    stopHeartbeat();
    {
        std::lock_guard<std::mutex> q(saveMutex_);
        saverStop_ = true;
    }
    saveCv_.notify_one();
    if (saver_.joinable()) saver_.join();
}

void PlcInterface::putFloat(std::uint16_t* block, std::uint16_t offset, double v) const {
    io::encodeFloat32(static_cast<float>(v), opt_.wordOrder, block + offset);
}
void PlcInterface::putUint32(std::uint16_t* block, std::uint16_t offset, std::uint32_t v) const {
    io::encodeUint32(v, opt_.wordOrder, block + offset);
}

void MaxGapWindow::tick(std::int64_t monoNs) {
    if (lastNs_ >= 0) {
        const std::int64_t gap = monoNs - lastNs_;
        // A smaller gap before a larger one can never be the maximum again: only decreasing gaps stay.
        while (!gaps_.empty() && gaps_.back().second <= gap) gaps_.pop_back();
        gaps_.emplace_back(monoNs, gap);
    }
    lastNs_ = monoNs;
    while (!gaps_.empty() && gaps_.front().first < monoNs - windowNs_) gaps_.pop_front();
}

void PlcInterface::writeIdentityBlock() {
    std::uint16_t b[reg::kIdentityBlock] = {};
    b[reg::kMapVersion - reg::kIdentity] = kRegisterMapVersion;
    int major = 0, minor = 0, patch = 0;
    (void)std::sscanf(HOTGAUGE_VERSION, "%d.%d.%d", &major, &minor, &patch);
    b[reg::kSoftwareMajor - reg::kIdentity] = static_cast<std::uint16_t>(major);
    b[reg::kSoftwareMinor - reg::kIdentity] = static_cast<std::uint16_t>(minor);
    b[reg::kSoftwarePatch - reg::kIdentity] = static_cast<std::uint16_t>(patch);
    putFloat(b, reg::kTestFloat - reg::kIdentity, kTestPatternFloat);
    b[reg::kTestWord - reg::kIdentity] = kTestPatternWord;
    table_.update(reg::kIdentity, std::span<const std::uint16_t>(b, reg::kIdentityBlock));
    const std::uint16_t kept = opt_.setpointsKept ? 1 : 0;
    table_.update(reg::kSetpointsKept, std::span<const std::uint16_t>(&kept, 1));
}

void PlcInterface::writeGapRegister(std::int64_t gapNs) {
    std::uint16_t b[2];
    putUint32(b, 0, static_cast<std::uint32_t>(std::clamp<std::int64_t>(gapNs / 1'000'000, 0, 0xFFFFFFFFLL)));
    table_.update(reg::kHeartbeatMaxGapMs, std::span<const std::uint16_t>(b, 2));
}

void PlcInterface::writeMeasurementBlock() {
    std::uint16_t b[reg::kMeasurementBlock] = {};
    const measure::Measurement& m = last_.m;
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const bool valid = last_.sequence && m.valid;
    putFloat(b, reg::kDiameter, valid ? m.diameterMm : nan);
    putFloat(b, reg::kHeight, valid ? m.heightMm : nan);
    putFloat(b, reg::kDeviation, valid ? m.diameterMm - setpoints_.nominalMm : nan);
    putFloat(b, reg::kDiameterSigma, valid ? m.diameterSigmaMm : nan);
    putFloat(b, reg::kHeightSigma, valid ? m.heightSigmaMm : nan);
    const unsigned a = alarms_.state().active;
    std::uint16_t status = 0;
    if (valid) status |= kStatusValid;
    if (last_.sequence && m.barPresent) status |= kStatusBarPresent;
    if (a & kUnder) status |= kStatusUnder;
    if (a & kOver) status |= kStatusOver;
    if (a & kWarning) status |= kStatusWarning;
    if (last_.cameraUp[0]) status |= kStatusLeftOk;
    if (last_.cameraUp[1]) status |= kStatusRightOk;
    if (calibrated_) status |= kStatusCalibrated;
    if (last_.sequence && (!last_.cameraUp[0] || !last_.cameraUp[1])) status |= kStatusDegraded;
    if (opt_.simulatedInput) status |= kStatusSimulated;
    if (!opt_.setpointsKept) status |= kStatusSetpointsNotKept;
    b[reg::kStatus] = status;
    b[reg::kSequence] = static_cast<std::uint16_t>(last_.sequence & 0xFFFF);
    b[reg::kHeartbeat] = heartbeat_;
    // The planar branch's Q_R is not known yet when the registers are published (it follows in the
    // CSV): the int16 "no value", as for a pair without one.
    b[reg::kQuality] = std::isfinite(m.qr) ? static_cast<std::uint16_t>(static_cast<std::int16_t>(
                                                 std::lround(std::clamp(m.qr, -100.0, 100.0) * 10)))
                                           : kNoQuality;
    const std::uint32_t age = lastMonoNs_ ? static_cast<std::uint32_t>(std::min<std::int64_t>(
                                                (monoNowNs() - lastMonoNs_) / 1'000'000, 0xFFFFFFFELL))
                                          : 0xFFFFFFFFu;  // no measurement yet
    putUint32(b, reg::kAgeMs, age);
    const BarSummary bs = bars_.summary();
    putFloat(b, reg::kBarMean, bs.meanMm);
    putFloat(b, reg::kBarMin, bs.minMm);
    putFloat(b, reg::kBarMax, bs.maxMm);
    b[reg::kBarsCounted] = static_cast<std::uint16_t>(bs.barsCounted & 0xFFFF);
    b[reg::kAlarmsCounted] = static_cast<std::uint16_t>(alarms_.state().raisedCount & 0xFFFF);
    table_.update(0, std::span<const std::uint16_t>(b, reg::kMeasurementBlock));
}

void PlcInterface::writeSetpointBlock() {
    std::uint16_t b[reg::kSetpointBlock] = {};
    putFloat(b, reg::kNominal - reg::kSetpoints, setpoints_.nominalMm);
    putFloat(b, reg::kTolMinus - reg::kSetpoints, setpoints_.toleranceMinusMm);
    putFloat(b, reg::kTolPlus - reg::kSetpoints, setpoints_.tolerancePlusMm);
    putFloat(b, reg::kWarning - reg::kSetpoints, setpoints_.warningFraction);
    b[reg::kProductId - reg::kSetpoints] = static_cast<std::uint16_t>(setpoints_.productId);
    b[reg::kAcknowledge - reg::kSetpoints] = 0;  // a command, not a state: reads 0
    table_.update(reg::kSetpoints, std::span<const std::uint16_t>(b, reg::kSetpointBlock));
}

void PlcInterface::publish(const PublishedMeasurement& p) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto log = io::moduleLogger("plc");
    last_ = p;
    lastMonoNs_ = p.publishedMonoNs;
    const unsigned changed = alarms_.update(p.m.valid, p.m.diameterMm, setpoints_);
    for (unsigned bit : {kUnder, kOver, kWarning}) {
        if (!(changed & bit)) continue;
        const bool on = alarms_.state().active & bit;
        if (on)
            log->warn("{} alarm ON: {:.3f} mm against {:.3f} -{:.3f}/+{:.3f} mm (product {})", alarmName(bit),
                      p.m.diameterMm, setpoints_.nominalMm, setpoints_.toleranceMinusMm,
                      setpoints_.tolerancePlusMm, setpoints_.productId);
        else
            log->info("{} alarm off", alarmName(bit));
    }
    if (bars_.update(p.publishedMonoNs, p.m.barPresent, p.m.valid, p.m.diameterMm, p.m.diameterSigmaMm)) {
        const BarSummary s = bars_.summary();
        if (s.inBar)
            log->info("bar {} in view", s.barsCounted);
        else if (s.samples)
            log->info(
                "bar {} gone: mean {:.3f} mm, mean σ {:.3f} mm, min {:.3f}, max {:.3f} ({} diameters, "
                "head and tail excluded)",
                s.barsCounted, s.meanMm, s.meanSigmaMm, s.minMm, s.maxMm, s.samples);
        else
            log->info("bar {} gone (too short to count a diameter)", s.barsCounted);
    }
    writeMeasurementBlock();
}

bool PlcInterface::refuse(measure::Measurement& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    return opt_.sigmaRule && applySigmaRule(m, setpoints_);
}

void PlcInterface::health(const PipelineStats& s, const ServiceHealth& service) {
    std::uint16_t b[reg::kHealthBlock] = {};
    auto u32 = [](std::int64_t v) { return static_cast<std::uint32_t>(v & 0xFFFFFFFF); };
    putUint32(b, reg::kLeftFrames - reg::kHealth, u32(s.camera[0].frames));
    putUint32(b, reg::kLeftDropped - reg::kHealth, u32(s.camera[0].dropped));
    putUint32(b, reg::kLeftReconnects - reg::kHealth, u32(s.camera[0].reconnects));
    putUint32(b, reg::kRightFrames - reg::kHealth, u32(s.camera[1].frames));
    putUint32(b, reg::kRightDropped - reg::kHealth, u32(s.camera[1].dropped));
    putUint32(b, reg::kRightReconnects - reg::kHealth, u32(s.camera[1].reconnects));
    putFloat(b, reg::kPairRate - reg::kHealth, s.pairRateHz);
    putFloat(b, reg::kLatencyP99 - reg::kHealth, s.latency.p99Ms);
    putUint32(b, reg::kPublished - reg::kHealth, u32(s.published));
    putUint32(b, reg::kUnpaired - reg::kHealth, u32(s.camera[0].unpaired + s.camera[1].unpaired));
    table_.update(reg::kHealth, std::span<const std::uint16_t>(b, reg::kHealthBlock));

    std::uint16_t b2[reg::kHealth2Block] = {};
    putUint32(b2, reg::kCsvRowsNotWritten - reg::kHealth2, u32(service.csvRowsNotWritten));
    putUint32(b2, reg::kLeftErrorFrames - reg::kHealth2, u32(s.camera[0].errorFrames));
    putUint32(b2, reg::kRightErrorFrames - reg::kHealth2, u32(s.camera[1].errorFrames));
    putUint32(b2, reg::kRefusedWrongUnit - reg::kHealth2, u32(service.refusedWrongUnit));
    putUint32(b2, reg::kRefusedBadAddress - reg::kHealth2, u32(service.refusedBadAddress));
    putUint32(b2, reg::kRefusedBadFunction - reg::kHealth2, u32(service.refusedBadFunction));
    putUint32(b2, reg::kRefusedBadQuantity - reg::kHealth2, u32(service.refusedBadQuantity));
    std::int64_t savesFailed = 0;
    {
        std::lock_guard<std::mutex> lock(mutex_);
        savesFailed = savesFailed_;
    }
    putUint32(b2, reg::kSetpointSavesFailed - reg::kHealth2, u32(savesFailed));
    table_.update(reg::kHealth2, std::span<const std::uint16_t>(b2, reg::kHealth2Block));
}

std::uint8_t PlcInterface::onWrite(std::uint16_t start, std::span<const std::uint16_t> words,
                                   const io::RegisterTable::Done& done) {
    constexpr std::uint8_t kIllegalValue = 3;
    auto log = io::moduleLogger("plc");
    const int first = start - reg::kSetpoints, last = first + static_cast<int>(words.size()) - 1;
    // A float is two registers: writing one half would apply a value the PLC never meant.
    for (int f = 0; f < 8; f += 2) {
        const bool lo = first <= f && f <= last, hi = first <= f + 1 && f + 1 <= last;
        if (lo != hi) {
            log->warn(
                "PLC wrote half of the 32-bit setpoint at register {}: refused (exception 03); write both "
                "registers",
                reg::kSetpoints + f);
            return kIllegalValue;
        }
    }
    std::lock_guard<std::mutex> lock(mutex_);
    std::array<std::uint16_t, reg::kSetpointBlock> b = latestWords_;
    if (inFlight_ == 0 && !table_.read(reg::kSetpoints, b)) return kIllegalValue;
    for (size_t i = 0; i < words.size(); ++i) b[static_cast<size_t>(first) + i] = words[i];
    const bool ackWritten = first <= 9 && 9 <= last;
    if (ackWritten && b[9] != 1) {
        log->warn("PLC wrote {} to the acknowledge register {}: only 1 acknowledges; refused (exception 03)",
                  b[9], reg::kAcknowledge);
        return kIllegalValue;
    }
    Setpoints s;
    s.nominalMm = io::decodeFloat32(&b[0], opt_.wordOrder);
    s.toleranceMinusMm = io::decodeFloat32(&b[2], opt_.wordOrder);
    s.tolerancePlusMm = io::decodeFloat32(&b[4], opt_.wordOrder);
    s.warningFraction = io::decodeFloat32(&b[6], opt_.wordOrder);
    s.productId = b[8];
    if (std::string why = checkSetpoints(s); !why.empty()) {
        log->warn("PLC setpoints refused (exception 03): {}", why);
        return kIllegalValue;
    }
    // The PLC's first write takes over from the config's defaults even with the same values (a
    // reload must not change them then), so it is kept too; and a value equal to one still being
    // saved is not on disk yet either.
    const bool setpointsWritten = first <= 8;
    const bool change = setpointsWritten && (inFlight_ > 0 || !(s == setpoints_) || !plcInForce_);
    if (change && opt_.persist) {
        // Kept first, applied after: a PLC told "done" must find the same setpoints after a restart.
        b[9] = 0;
        latestWords_ = b;
        ++inFlight_;
        {
            std::lock_guard<std::mutex> q(saveMutex_);
            saveQueue_.push_back({s, ackWritten, done});
        }
        saveCv_.notify_one();
        return io::RegisterTable::kDeferred;
    }
    if (change) applyFromPlc(s, 1);
    if (ackWritten) acknowledgeFromPlc();
    writeSetpointBlock();
    writeMeasurementBlock();
    return 0;
}

void PlcInterface::applyFromPlc(const Setpoints& s, int writes) {
    const bool changed = !(s == setpoints_);
    setpoints_ = s;
    plcInForce_ = true;
    if (!changed) return;
    io::moduleLogger("plc")->info(
        "setpoints from the PLC: product {}, nominal {:.3f} mm, -{:.3f}/+{:.3f} mm, warning at {:.0f} % of "
        "the "
        "tolerance; applied from the next measurement{}{}",
        s.productId, s.nominalMm, s.toleranceMinusMm, s.tolerancePlusMm, 100.0 * s.warningFraction,
        writes > 1 ? fmt::format(" ({} writes during one save: the latest kept)", writes) : "",
        opt_.setpointsKept ? "" : " (not kept over a restart: the state dir is not usable)");
}

void PlcInterface::acknowledgeFromPlc() {
    const unsigned cleared = alarms_.acknowledge();
    io::moduleLogger("plc")->info("alarms acknowledged by the PLC{}",
                                  cleared ? "; latched alarms cleared" : "");
}

void PlcInterface::save() {
    for (;;) {
        std::vector<SaveRequest> batch;
        {
            std::unique_lock<std::mutex> q(saveMutex_);
            saveCv_.wait(q, [this] { return saverStop_ || !saveQueue_.empty(); });
            if (saveQueue_.empty()) return;  // stopping, nothing left to answer
            batch.swap(saveQueue_);
        }
        const Setpoints latest = batch.back().values;
        const std::string err = opt_.persist(latest);
        {
            std::lock_guard<std::mutex> lock(mutex_);
            inFlight_ -= static_cast<int>(batch.size());
            if (err.empty()) {
                applyFromPlc(latest, static_cast<int>(batch.size()));
                for (const SaveRequest& r : batch)
                    if (r.acknowledge) acknowledgeFromPlc();
                writeSetpointBlock();
                writeMeasurementBlock();
            } else {
                savesFailed_ += static_cast<std::int64_t>(batch.size());
                io::moduleLogger("plc")->error(
                    "PLC setpoints refused (exception 04) and not applied: they could not be kept for a "
                    "restart: {}",
                    err);
            }
        }
        // Answered outside the lock: the server's reply path must never wait for the register map.
        constexpr std::uint8_t kDeviceFailure = 4;
        for (const SaveRequest& r : batch)
            if (r.done) r.done(err.empty() ? 0 : kDeviceFailure);
    }
}

void PlcInterface::startHeartbeat() {
    if (beating_.exchange(true)) return;
    beat_ = std::thread([this] {
        pthread_setname_np(pthread_self(), "hg-heartbeat");
        beat();
    });
}

void PlcInterface::beat() {
    using std::chrono::steady_clock;
    constexpr auto kPeriod = std::chrono::milliseconds(100);
    auto next = steady_clock::now() + kPeriod;
    while (beating_.load()) {
        std::this_thread::sleep_until(next);
        const auto now = steady_clock::now();
        // Ticks missed by a stall (SIGSTOP, an overloaded machine) are not made up in a burst: the
        // heartbeat counts ticks served, so a stall shows as a pause and in the gap register.
        next = now - next >= kPeriod ? now + kPeriod : next + kPeriod;
        std::lock_guard<std::mutex> lock(mutex_);
        ++heartbeat_;
        gaps_.tick(monoNowNs());
        writeMeasurementBlock();
        writeGapRegister(gaps_.maxGapNs());
    }
}

void PlcInterface::stopHeartbeat() {
    if (!beating_.exchange(false)) return;
    if (beat_.joinable()) beat_.join();
}

Setpoints PlcInterface::setpoints() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return setpoints_;
}
AlarmState PlcInterface::alarms() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return alarms_.state();
}
BarSummary PlcInterface::bars() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return bars_.summary();
}
void PlcInterface::setRules(const AlarmOptions& alarms, const BarStatisticsOptions& bars, bool sigmaRule) {
    std::lock_guard<std::mutex> lock(mutex_);
    opt_.alarms = alarms;
    opt_.bars = bars;
    opt_.sigmaRule = sigmaRule;
    alarms_.setOptions(alarms);
    bars_.setOptions(bars);
}

DefaultsOutcome PlcInterface::setDefaults(const Setpoints& defaults) {
    std::lock_guard<std::mutex> lock(mutex_);
    const Setpoints d = asRegistered(defaults);
    if (plcInForce_) return DefaultsOutcome::PlcSetpointsInForce;
    if (d == setpoints_) return DefaultsOutcome::Unchanged;
    setpoints_ = d;
    writeSetpointBlock();
    writeMeasurementBlock();
    return DefaultsOutcome::Applied;
}

bool PlcInterface::plcSetpointsInForce() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return plcInForce_;
}

void PlcInterface::setCalibrated(bool loaded) {
    std::lock_guard<std::mutex> lock(mutex_);
    calibrated_ = loaded;
    writeMeasurementBlock();
}

}  // namespace hotgauge::pipeline
