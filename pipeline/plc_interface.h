// The PLC's view of the gauge: the register map of docs/registers.md kept up to date from every
// publication (measurement block, alarms, bar statistics, health), the heartbeat, and the
// setpoints the PLC writes (validated, applied from the next measurement, persisted).
//
// Thread-safety: publish() from the publish thread; the Modbus server's thread calls the write
// handler; the heartbeat thread ticks every 100 ms; the saver thread keeps setpoints on disk;
// health() from the owner; refuse() from the publish thread. One mutex guards the state all of
// them change; every register write of a measurement is one table update.
#pragma once

#include <array>
#include <atomic>
#include <condition_variable>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "core/setpoints.h"
#include "io/modbus_table.h"
#include "io/modbus_words.h"
#include "pipeline/pipeline.h"
#include "pipeline/tolerance.h"

namespace hotgauge::pipeline {

// Register addresses (the contract with the PLC: docs/registers.md; keep them).
namespace reg {
inline constexpr std::uint16_t kDiameter = 0, kHeight = 2, kDeviation = 4, kStatus = 6, kSequence = 7,
                               kHeartbeat = 8, kQuality = 9, kAgeMs = 10, kBarMean = 12, kBarMin = 14,
                               kBarMax = 16, kBarsCounted = 18, kAlarmsCounted = 19, kDiameterSigma = 20,
                               kHeightSigma = 22;
inline constexpr std::uint16_t kMeasurementBlock = 24;  // registers 0..23
// What client push mode writes to a PLC: 0..19, the block of map version 3. A PLC set up for that
// may use its holding registers after them for something else: the uncertainties are not pushed
// into them unasked.
inline constexpr std::uint16_t kPushedBlock = 20;
inline constexpr std::uint16_t kHealth = 30;  // 30..49
inline constexpr std::uint16_t kLeftFrames = 30, kLeftDropped = 32, kLeftReconnects = 34, kRightFrames = 36,
                               kRightDropped = 38, kRightReconnects = 40, kPairRate = 42, kLatencyP99 = 44,
                               kPublished = 46, kUnpaired = 48;
inline constexpr std::uint16_t kHealthBlock = 20;
// The second health block, 50..79: what the first had no room for. 50..65 and 68 are written by
// health(), 66..67 by the heartbeat thread (two blocks of their own, never overlapping).
inline constexpr std::uint16_t kHealth2 = 50;
inline constexpr std::uint16_t kCsvRowsNotWritten = 50, kLeftErrorFrames = 52, kRightErrorFrames = 54,
                               kRefusedWrongUnit = 56, kRefusedBadAddress = 58, kRefusedBadFunction = 60,
                               kRefusedBadQuantity = 62, kSetpointSavesFailed = 64, kHeartbeatMaxGapMs = 66,
                               kSetpointsKept = 68;
inline constexpr std::uint16_t kHealth2Block = 16;  // 50..65 (health())
// Identification and the test pattern, 80..99: fixed from start, for checking a PLC's setup.
inline constexpr std::uint16_t kIdentity = 80;
inline constexpr std::uint16_t kMapVersion = 80, kSoftwareMajor = 81, kSoftwareMinor = 82,
                               kSoftwarePatch = 83, kTestFloat = 84, kTestWord = 86;
inline constexpr std::uint16_t kIdentityBlock = 20;
inline constexpr std::uint16_t kSetpoints = 100;  // 100..109
inline constexpr std::uint16_t kNominal = 100, kTolMinus = 102, kTolPlus = 104, kWarning = 106,
                               kProductId = 108, kAcknowledge = 109;
inline constexpr std::uint16_t kSetpointBlock = 10;
inline constexpr std::uint16_t kTableSize = 110;
}  // namespace reg

// Version of this register map (register 80): 1 was 0..49 and 100..109 alone; 2 added 50..99; 3:
// register 9 reads kNoQuality, the registers being published before the planar branch's Q_R is known;
// 4 added the uncertainties 20..23 to the measurement block.
inline constexpr std::uint16_t kRegisterMapVersion = 4;
// Register 9 without a value: the int16 minimum, outside Q_R's -1000..1000.
inline constexpr std::uint16_t kNoQuality = 0x8000;
// The test pattern (registers 84..86): a float whose four bytes all differ, in the configured word
// order, and a word whose two bytes differ, so a wrong order or an address off by one shows.
inline constexpr float kTestPatternFloat = 123456.0f;  // 0x47F12000
inline constexpr std::uint16_t kTestPatternWord = 0x1234;

// Status bits of register 6.
enum StatusBit : std::uint16_t {
    kStatusValid = 1u << 0,
    kStatusBarPresent = 1u << 1,
    kStatusUnder = 1u << 2,
    kStatusOver = 1u << 3,
    kStatusWarning = 1u << 4,
    kStatusLeftOk = 1u << 5,
    kStatusRightOk = 1u << 6,
    kStatusCalibrated = 1u << 7,
    kStatusDegraded = 1u << 8,
    kStatusSimulated = 1u << 9,          // the frames come from a replay or the synthetic station
    kStatusSetpointsNotKept = 1u << 10,  // the state dir is not usable: setpoints are lost at a restart
};

// What the service around the pipeline counts, for the second health block (50..65).
struct ServiceHealth {
    std::int64_t csvRowsNotWritten = 0;
    // Modbus requests refused, per cause (io::ModbusServerStats).
    std::int64_t refusedWrongUnit = 0, refusedBadAddress = 0, refusedBadFunction = 0, refusedBadQuantity = 0;
};

// The longest gap between two heartbeat ticks within a sliding window (register 66-67): a stall
// of the whole process (SIGSTOP, swapping) shows here even after the heartbeat runs again.
// Thread-bound (the heartbeat thread).
class MaxGapWindow {
  public:
    explicit MaxGapWindow(std::int64_t windowNs) : windowNs_(windowNs) {}
    // One tick at `monoNs` (non-decreasing); the first only starts the count.
    void tick(std::int64_t monoNs);
    // The longest gap between two ticks of which the later is within the window before the last tick.
    [[nodiscard]] std::int64_t maxGapNs() const { return gaps_.empty() ? 0 : gaps_.front().second; }

  private:
    std::int64_t windowNs_;
    std::int64_t lastNs_ = -1;
    std::deque<std::pair<std::int64_t, std::int64_t>> gaps_;  // (tick, gap before it), gaps decreasing
};

struct PlcOptions {
    io::WordOrder wordOrder = io::WordOrder::ABCD;
    AlarmOptions alarms;
    BarStatisticsOptions bars;
    // Called whenever the PLC changed the setpoints, to keep them for a restart; returns "" or
    // why they could not be kept: the write is then refused (exception 04) and not applied. Empty:
    // they are not kept (setpointsKept false, or a test).
    std::function<std::string(const Setpoints&)> persist;
    bool sigmaRule = false;       // tolerance.sigma_rule_mode on (refuse(), applySigmaRule)
    bool setpointsKept = true;    // false: the state dir is not usable (status bit 10, register 68)
    bool simulatedInput = false;  // replay or synthetic frames (status bit 9)
};

// What a reloaded config's tolerance defaults did (setDefaults).
enum class DefaultsOutcome { Unchanged, Applied, PlcSetpointsInForce };

// Also the pipeline's publication rule: the sigma rule needs the tolerance in force, which is here.
class PlcInterface final : public MeasurementSink, public PublicationRule {
  public:
    // `table` must have reg::kTableSize registers; the setpoint range becomes writable. `fromPlc`:
    // the initial setpoints are the PLC's (kept from the last run), not the config's defaults.
    PlcInterface(io::RegisterTable& table, const PlcOptions& options, const Setpoints& initial,
                 bool fromPlc = false);
    ~PlcInterface() override;

    // The registers follow the pair as soon as it is observed (the true diameter is final then).
    [[nodiscard]] SinkTiming timing() const override { return SinkTiming::Observed; }
    void publish(const PublishedMeasurement& p) override;
    // The sigma rule (when on) against the setpoints in force; on the publish thread, before any
    // sink sees the measurement.
    bool refuse(measure::Measurement& m) override;
    // Health registers from the pipeline's figures (called by the owner, e.g. once a second).
    void health(const PipelineStats& s, const ServiceHealth& service = {});
    // Heartbeat (register 8) and measurement age (10-11) every 100 ms, whatever happens.
    void startHeartbeat();
    void stopHeartbeat();

    [[nodiscard]] Setpoints setpoints() const;
    [[nodiscard]] AlarmState alarms() const;
    [[nodiscard]] BarSummary bars() const;
    // A change of calibration state (bit 7).
    void setCalibrated(bool loaded);
    // A reloaded config's alarm, bar and sigma rules (state kept; the setpoints stay the PLC's).
    void setRules(const AlarmOptions& alarms, const BarStatisticsOptions& bars, bool sigmaRule);
    // A reloaded config's tolerance defaults: they apply when no PLC setpoint is in force (the PLC
    // never wrote, nor did it before a restart); the PLC's setpoints, once written, stay.
    DefaultsOutcome setDefaults(const Setpoints& defaults);
    // True once the setpoints in force are the PLC's.
    [[nodiscard]] bool plcSetpointsInForce() const;

  private:
    std::uint8_t onWrite(std::uint16_t start, std::span<const std::uint16_t> words,
                         const io::RegisterTable::Done& done);
    void applyFromPlc(const Setpoints& s, int writes);  // with mutex_ held
    void acknowledgeFromPlc();                          // with mutex_ held
    void save();                                        // the saver thread
    void writeMeasurementBlock();                       // with mutex_ held
    void writeSetpointBlock();                          // with mutex_ held
    void writeIdentityBlock();
    void writeGapRegister(std::int64_t gapNs);  // with mutex_ held
    void beat();                                // the heartbeat thread
    void putFloat(std::uint16_t* block, std::uint16_t offset, double v) const;
    void putUint32(std::uint16_t* block, std::uint16_t offset, std::uint32_t v) const;

    io::RegisterTable& table_;
    PlcOptions opt_;
    mutable std::mutex mutex_;
    Setpoints setpoints_;
    ToleranceAlarms alarms_;
    BarStatistics bars_;
    PublishedMeasurement last_;
    std::int64_t lastMonoNs_ = 0;  // when the last measurement was published
    std::uint16_t heartbeat_ = 0;
    MaxGapWindow gaps_{60'000'000'000LL};  // the last minute
    bool plcInForce_ = false;
    std::int64_t savesFailed_ = 0;
    bool calibrated_ = true;
    std::atomic<bool> beating_{false};
    std::thread beat_;

    // Setpoint saves (with fsync) run on a thread of their own so the Modbus server keeps serving
    // the pollers; a write is answered once its value is on disk (or refused with 04). Writes that
    // arrive during a save are saved together: the latest value wins, each gets its answer.
    struct SaveRequest {
        Setpoints values;
        bool acknowledge = false;
        io::RegisterTable::Done done;
    };
    std::mutex saveMutex_;
    std::condition_variable saveCv_;
    std::vector<SaveRequest> saveQueue_;  // guarded by saveMutex_
    bool saverStop_ = false;              // guarded by saveMutex_
    std::thread saver_;
    // Guarded by mutex_: writes handed to the saver and not yet answered, and the setpoint words
    // they leave (the next write merges with these, not with the registers still in force).
    int inFlight_ = 0;
    std::array<std::uint16_t, reg::kSetpointBlock> latestWords_{};
};

}  // namespace hotgauge::pipeline
