// Live figures of the pipeline (processing time per stage, latency, pairing error, drops,
// queue depths): kept by the stages as they run, read by the status line, the periodic log
// summary and the Modbus health registers.
//
// Thread-safety: SampleWindow::add from one stage thread, summary() from any thread (a small
// mutex per window, touched once per pair: nothing a 30 Hz pipeline notices).
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <mutex>
#include <string>

namespace hotgauge::pipeline {

struct WindowSummary {
    std::int64_t count = 0;  // samples in the window (at most its capacity)
    double meanMs = 0, p50Ms = 0, p99Ms = 0, maxMs = 0;
};

// The last kCapacity samples of one duration (nanoseconds).
class SampleWindow {
  public:
    static constexpr size_t kCapacity = 1024;

    void add(std::int64_t ns) {
        std::lock_guard<std::mutex> lock(mutex_);
        values_[next_] = ns;
        next_ = (next_ + 1) % kCapacity;
        count_ = std::min(count_ + 1, kCapacity);
    }

    [[nodiscard]] WindowSummary summary() const {
        std::array<std::int64_t, kCapacity> v;
        size_t n;
        {
            std::lock_guard<std::mutex> lock(mutex_);
            n = count_;
            std::copy(values_.begin(), values_.begin() + static_cast<std::ptrdiff_t>(n), v.begin());
        }
        WindowSummary s;
        s.count = static_cast<std::int64_t>(n);
        if (!n) return s;
        std::sort(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(n));
        double sum = 0;
        for (size_t i = 0; i < n; ++i) sum += static_cast<double>(v[i]);
        auto at = [&](double q) {
            return static_cast<double>(v[std::min(n - 1, static_cast<size_t>(q * static_cast<double>(n)))]) *
                   1e-6;
        };
        s.meanMs = sum / static_cast<double>(n) * 1e-6;
        s.p50Ms = at(0.5);
        s.p99Ms = at(0.99);
        s.maxMs = static_cast<double>(v[n - 1]) * 1e-6;
        return s;
    }

  private:
    mutable std::mutex mutex_;
    std::array<std::int64_t, kCapacity> values_{};
    size_t next_ = 0, count_ = 0;
};

// One camera as the capture stage sees it.
struct CameraHealth {
    std::string name;
    bool up = false;
    std::int64_t frames = 0;   // captured and handed on
    std::int64_t dropped = 0;  // lost: by the source (sequence gaps), by the capture stage
                               // (downstream full: oldest evicted; no free buffer), or paired
                               // while every stage was busy (live cameras: the next is fresher)
    std::int64_t droppedBySource = 0, droppedEvicted = 0, droppedNoBuffer = 0, droppedBusy = 0;
    std::int64_t errorFrames = 0;  // broken frames the source skipped
    std::int64_t unpaired = 0;     // captured but no partner within the tolerance / wait
    std::int64_t reconnects = 0;   // successful re-opens after a loss
    std::int64_t losses = 0;       // times it went down
    std::string lastProblem;       // why it is (or last was) down
};

enum class Stage { Observe = 0, Register = 1, Fuse = 2, Size = 3, Publish = 4 };
inline constexpr int kStageCount = 5;
[[nodiscard]] constexpr const char* stageName(int s) {
    constexpr const char* names[] = {"observe", "register", "fuse", "size", "publish"};
    return names[s];
}

// A snapshot: every figure read at about the same moment.
struct PipelineStats {
    CameraHealth camera[2];
    std::int64_t pairs = 0;      // paired and sent to be measured
    std::int64_t published = 0;  // measurements published (valid or not)
    std::int64_t valid = 0;
    WindowSummary stage[kStageCount];  // processing time per pair
    WindowSummary latency;             // capture timestamp of the later frame -> registers (observed)
    WindowSummary completeLatency;     // the same -> the complete row (after the planar branch)
    WindowSummary pairSkew;            // |right - left| timestamp of the pairs
    size_t queueDepth[7] = {};         // capture L, capture R, observe, register, fuse, size, publish
    std::int64_t stageErrors = 0;      // pairs a step failed on (an OpenCV error): refused, or planar NaN
    double pairRateHz = 0.0;           // published per second over the last few seconds
    bool finished = false;             // a finite replay has been measured to its end
};

}  // namespace hotgauge::pipeline
