// The watchdog decision: pings only while every thread's loop counter moves.
#include "daemon/watchdog.h"

#include <algorithm>
#include <cstdio>
#include <utility>

#include "core/check.h"

namespace hotgauge::service {
namespace {

// WATCHDOG_USEC beyond this (over a year) is as good as none; keeps the ns arithmetic in range.
constexpr std::int64_t kMaxPeriodUs = 366LL * 24 * 3600 * 1'000'000;

}  // namespace

WatchdogMonitor::WatchdogMonitor(std::int64_t periodUs, std::vector<std::string> threadNames,
                                 std::int64_t graceUs)
    : periodUs_(periodUs > 0 ? std::min(periodUs, kMaxPeriodUs) : 0),
      graceUs_(graceUs > 0     ? std::min(graceUs, kMaxPeriodUs)
               : periodUs_ > 0 ? periodUs_ / 2
                               : kDefaultGraceUs),
      names_(std::move(threadNames)) {
    HG_ASSERT(names_.size() <= 64, "the stalled set is a 64-bit mask");
    atLastPing_.assign(names_.size(), 0);
    lastSeen_.assign(names_.size(), 0);
    lastChangeNs_.assign(names_.size(), 0);
}

WatchdogVerdict WatchdogMonitor::update(std::span<const std::int64_t> beats, std::int64_t monoNs) {
    HG_ASSERT(beats.size() == names_.size(), "one counter per named thread");
    WatchdogVerdict v;
    const std::size_t n = names_.size();
    if (!started_) {
        // The manager's clock starts at READY=1: the baseline is "everyone just counted".
        started_ = true;
        nowNs_ = lastPingNs_ = monoNs;
        for (std::size_t t = 0; t < n; ++t) {
            atLastPing_[t] = lastSeen_[t] = beats[t];
            lastChangeNs_[t] = monoNs;
        }
        return v;
    }
    HG_ASSERT(monoNs >= nowNs_, "CLOCK_MONOTONIC does not go back");
    nowNs_ = monoNs;

    const std::int64_t graceNs = graceUs_ * 1000;
    std::uint64_t mask = 0;
    bool allMovedSincePing = true;
    for (std::size_t t = 0; t < n; ++t) {
        // Any change counts: the counters are reset to 0 when a pipeline starts again.
        if (beats[t] != lastSeen_[t]) {
            lastSeen_[t] = beats[t];
            lastChangeNs_[t] = monoNs;
        }
        if (monoNs - lastChangeNs_[t] > graceNs) mask |= std::uint64_t{1} << t;
        if (beats[t] == atLastPing_[t]) allMovedSincePing = false;
    }
    v.stalled = mask != 0;
    v.stalledMask = mask;
    v.stallChanged = mask != stalledMask_;
    stalledMask_ = mask;

    if (enabled() && !v.stalled && allMovedSincePing && monoNs - lastPingNs_ >= periodUs_ * 500) {
        v.ping = true;
        lastPingNs_ = monoNs;
        for (std::size_t t = 0; t < n; ++t) atLastPing_[t] = beats[t];
    }
    return v;
}

std::int64_t WatchdogMonitor::nextPingDueMonoNs() const {
    if (!enabled() || !started_) return 0;
    return lastPingNs_ + periodUs_ * 500;
}

std::string WatchdogMonitor::stalledNames() const {
    std::string s;
    for (std::size_t t = 0; t < names_.size(); ++t) {
        if (!(stalledMask_ & (std::uint64_t{1} << t))) continue;
        if (!s.empty()) s += ", ";
        s += names_[t];
    }
    return s;
}

std::int64_t WatchdogMonitor::silentNs(int t) const {
    HG_ASSERT(t >= 0 && static_cast<std::size_t>(t) < names_.size(), "a thread the monitor knows");
    return started_ ? nowNs_ - lastChangeNs_[static_cast<std::size_t>(t)] : 0;
}

std::string WatchdogMonitor::describeStall() const {
    std::string s;
    for (std::size_t t = 0; t < names_.size(); ++t) {
        if (!(stalledMask_ & (std::uint64_t{1} << t))) continue;
        char buf[160];
        std::snprintf(buf, sizeof buf, "thread %s has not turned for %.1f s", names_[t].c_str(),
                      static_cast<double>(silentNs(static_cast<int>(t))) / 1e9);
        if (!s.empty()) s += "; ";
        s += buf;
    }
    return s;
}

}  // namespace hotgauge::service
