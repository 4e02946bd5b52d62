// Setpoint checks, debounced tolerance alarms, per-bar statistics.
#include "pipeline/tolerance.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>

namespace hotgauge::pipeline {

bool applySigmaRule(measure::Measurement& m, const Setpoints& sp) {
    if (!m.valid) return false;
    const double quarter = 0.25 * std::min(sp.toleranceMinusMm, sp.tolerancePlusMm);
    if (m.diameterSigmaMm <= quarter) return false;  // false for NaN as well: refused below
    char text[measure::ReasonText::kCapacity + 1];
    if (std::isfinite(m.diameterSigmaMm))
        std::snprintf(text, sizeof text, "sigma %.3f mm > a quarter of the tolerance (%.3f mm)",
                      m.diameterSigmaMm, quarter);
    else
        std::snprintf(text, sizeof text, "sigma unknown: cannot hold a quarter of the tolerance (%.3f mm)",
                      quarter);
    m.valid = false;
    m.invalidReason = text;
    return true;
}

void ToleranceAlarms::step(One& a, bool beyond, bool inside) {
    if (!a.raw) {
        a.run = beyond ? a.run + 1 : 0;
        if (a.run >= opt_.debounceCount) {
            a.raw = true;
            a.run = 0;
            a.latched = opt_.latched;
        }
    } else {
        a.run = inside ? a.run + 1 : 0;
        if (a.run >= opt_.debounceCount) {
            a.raw = false;
            a.run = 0;
        }
    }
}

unsigned ToleranceAlarms::update(bool valid, double d, const Setpoints& sp) {
    const unsigned before = state_.active;
    if (!valid || !std::isfinite(d)) {
        // Nothing known about the bar: keep the alarms as they are, but a run in progress must
        // start again (debounce means consecutive valid measurements).
        under_.run = over_.run = warning_.run = 0;
    } else {
        const double lower = sp.nominalMm - sp.toleranceMinusMm, upper = sp.nominalMm + sp.tolerancePlusMm;
        const double hm = opt_.hysteresisFraction * sp.toleranceMinusMm,
                     hp = opt_.hysteresisFraction * sp.tolerancePlusMm;
        step(under_, d < lower, d >= lower + hm);
        step(over_, d > upper, d <= upper - hp);
        // The warning band: past the warning fraction of the tolerance but still inside it.
        const double wl = sp.nominalMm - sp.warningFraction * sp.toleranceMinusMm;
        const double wu = sp.nominalMm + sp.warningFraction * sp.tolerancePlusMm;
        const bool inBand = (d < wl && d >= lower) || (d > wu && d <= upper);
        const bool clear = (d >= wl + hm && d <= wu - hp) || d < lower || d > upper;
        step(warning_, inBand, clear);
    }
    unsigned active = 0;
    if (under_.raw || under_.latched) active |= kUnder;
    if (over_.raw || over_.latched) active |= kOver;
    if (warning_.raw || warning_.latched) active |= kWarning;
    state_.active = active;
    // Counted as the PLC sees them: a rise hidden by a latched alarm still on is not a new alarm.
    state_.raisedCount += std::popcount(active & ~before);
    return before ^ active;
}

unsigned ToleranceAlarms::acknowledge() {
    const unsigned before = state_.active;
    under_.latched = over_.latched = warning_.latched = false;
    unsigned active = 0;
    if (under_.raw) active |= kUnder;
    if (over_.raw) active |= kOver;
    if (warning_.raw) active |= kWarning;
    state_.active = active;
    return before ^ active;
}

void BarStatistics::include(const Sample& x) {
    const double d = x.diameterMm;
    if (n_ == 0) min_ = max_ = d;
    sum_ += d;
    min_ = std::min(min_, d);
    max_ = std::max(max_, d);
    ++n_;
    if (std::isfinite(x.sigmaMm)) sigmaSum_ += x.sigmaMm, ++sigmas_;
}

bool BarStatistics::update(std::int64_t monoNs, bool barPresent, bool valid, double diameterMm,
                           double diameterSigmaMm) {
    bool changed = false;
    presentRun_ = barPresent ? presentRun_ + 1 : 0;
    absentRun_ = barPresent ? 0 : absentRun_ + 1;
    if (!inBar_ && presentRun_ >= opt_.startCount) {
        inBar_ = true;
        barStartNs_ = monoNs;
        n_ = sigmas_ = 0;
        sum_ = min_ = max_ = sigmaSum_ = 0;
        pending_.clear();
        ++bars_;
        changed = true;
    } else if (inBar_ && absentRun_ >= opt_.endCount) {
        inBar_ = false;
        pending_.clear();  // its last tailExclusionS: the tail, not counted
        changed = true;
    }
    const auto headNs = static_cast<std::int64_t>(opt_.headExclusionS * 1e9);
    const auto tailNs = static_cast<std::int64_t>(opt_.tailExclusionS * 1e9);
    if (inBar_ && barPresent && valid && std::isfinite(diameterMm) && monoNs - barStartNs_ >= headNs)
        pending_.push_back({monoNs, diameterMm, diameterSigmaMm});
    // Only a pair with the bar in view moves the tail window on: the pairs after it left (until
    // the end is certain) must not push its last second into the statistics.
    while (barPresent && !pending_.empty() && pending_.front().monoNs <= monoNs - tailNs) {
        include(pending_.front());
        pending_.pop_front();
    }
    return changed;
}

BarSummary BarStatistics::summary() const {
    BarSummary s;
    s.inBar = inBar_;
    s.samples = n_;
    s.barsCounted = bars_;
    const double nan = std::nan("");
    s.meanMm = n_ ? sum_ / static_cast<double>(n_) : nan;
    s.minMm = n_ ? min_ : nan;
    s.maxMm = n_ ? max_ : nan;
    s.meanSigmaMm = sigmas_ ? sigmaSum_ / static_cast<double>(sigmas_) : nan;
    return s;
}

}  // namespace hotgauge::pipeline
