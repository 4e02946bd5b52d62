// What the PLC and the operators act on besides the diameter: the product's setpoints, the
// tolerance alarms (debounced, with hysteresis, optionally latched until acknowledged) and the
// statistics of the bar going through (head and tail excluded).
//
// Thread-bound: one thread (the publish thread) feeds measurements; setpoint changes and
// acknowledgements are handed over by the owner (PlcInterface) between measurements.
#pragma once

#include <cstdint>
#include <deque>
#include <string>

#include "core/measure/measure.h"
#include "core/setpoints.h"

namespace hotgauge::pipeline {

// tolerance.sigma_rule_mode on: a diameter whose 1-sigma uncertainty exceeds a quarter of the
// smaller of the two tolerances in force cannot place the bar inside or outside them, so a valid
// measurement of that kind is made not valid, with the reason ("sigma 0.310 mm > a quarter of the
// tolerance (0.250 mm)"); one without an uncertainty too (the engine gives every valid pair one).
// True when it refused `m`. Allocates nothing (the reason is a ReasonText).
bool applySigmaRule(measure::Measurement& m, const Setpoints& sp);

struct AlarmOptions {
    int debounceCount = 3;  // consecutive valid measurements beyond a limit to raise, within to clear
    double hysteresisFraction =
        0.1;               // of the tolerance: a raised alarm clears only this far inside the limit
    bool latched = false;  // raised alarms stay until acknowledged (and the cause is gone)
};

enum AlarmBit : unsigned { kUnder = 1u, kOver = 2u, kWarning = 4u };

struct AlarmState {
    unsigned active = 0;           // AlarmBit mask as shown to the PLC (latched ones included)
    std::int64_t raisedCount = 0;  // alarms raised since start: one per bit of `active` turning on
};

// Debounce and hysteresis per alarm: a condition must hold for debounceCount consecutive valid
// measurements to raise its alarm and must be gone (inside the limit by the hysteresis) for as
// many to clear it. Measurements that are not valid neither raise nor clear (they say nothing
// about the bar) but break a run in progress.
class ToleranceAlarms {
  public:
    explicit ToleranceAlarms(const AlarmOptions& options) : opt_(options) {}

    // Feeds one measurement; returns the AlarmBit mask of alarms that changed.
    unsigned update(bool valid, double diameterMm, const Setpoints& sp);
    // Operator or PLC acknowledgement: latched alarms whose condition is gone clear now.
    unsigned acknowledge();
    [[nodiscard]] const AlarmState& state() const { return state_; }
    // A reloaded config: the alarms keep their state, the new rules apply from the next measurement.
    void setOptions(const AlarmOptions& options) { opt_ = options; }

  private:
    struct One {
        bool raw = false;      // debounced condition
        bool latched = false;  // kept until acknowledged
        int run = 0;           // consecutive measurements disagreeing with `raw`
    };
    void step(One& a, bool beyond, bool inside);

    AlarmOptions opt_;
    One under_, over_, warning_;
    AlarmState state_;
};

struct BarStatisticsOptions {
    int startCount = 3;           // consecutive pairs with a bar present to start a bar
    int endCount = 5;             // consecutive pairs without one to end it
    double headExclusionS = 1.0;  // diameters this long after the bar starts are not counted
    double tailExclusionS = 1.0;  // nor this long before it ends (held back until known not to be tail)
};

struct BarSummary {
    bool inBar = false;
    std::int64_t samples = 0;                 // valid diameters counted in the current (or last) bar
    double meanMm = 0, minMm = 0, maxMm = 0;  // NaN when samples == 0
    double meanSigmaMm = 0;        // the mean of those diameters' 1-sigma uncertainties; NaN without one
    std::int64_t barsCounted = 0;  // bars that started since start
};

// Per-bar statistics: a bar starts when it appears and ends when it leaves; its head and tail are
// excluded by time (the gauge does not know the bar's speed, so a length is given as time at the
// line speed). Values are included once they are older than the tail exclusion, so a tail is
// never counted; statistics reset at each new bar and stay readable after it left.
class BarStatistics {
  public:
    explicit BarStatistics(const BarStatisticsOptions& options) : opt_(options) {}
    // One publication (timestamp on CLOCK_MONOTONIC), as the sinks get it: only a valid diameter
    // counts. Returns true when a bar started or ended.
    bool update(std::int64_t monoNs, bool barPresent, bool valid, double diameterMm, double diameterSigmaMm);
    [[nodiscard]] BarSummary summary() const;
    void setOptions(const BarStatisticsOptions& options) { opt_ = options; }

  private:
    struct Sample {
        std::int64_t monoNs;
        double diameterMm, sigmaMm;
    };
    void include(const Sample& x);

    BarStatisticsOptions opt_;
    bool inBar_ = false;
    int presentRun_ = 0, absentRun_ = 0;
    std::int64_t barStartNs_ = 0;
    std::deque<Sample> pending_;  // valid diameters not yet past the tail window
    std::int64_t n_ = 0, bars_ = 0, sigmas_ = 0;
    double sum_ = 0, min_ = 0, max_ = 0, sigmaSum_ = 0;
};

}  // namespace hotgauge::pipeline
