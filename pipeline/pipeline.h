// The daemon's measuring pipeline: one thread per stage — capture (one per camera), pair,
// observe, then the planar branch (register, fuse, size), publish — connected by bounded SPSC
// rings that carry slot numbers of preallocated frame buffers and pair jobs
// (docs/architecture.md has the diagram). The registers get a pair as soon as it is observed;
// the CSV row follows when the planar branch has added its fields.
//
// Thread-safety: start(), stop() and the destructor from the owning thread; stats(), beats(),
// finished() from any thread. Sinks are called on the publish thread only.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "core/measure/measure.h"
#include "io/frame_source.h"
#include "pipeline/stats.h"

namespace hotgauge::pipeline {

// One publication: a measured pair, or (no pair) the news that a camera is down. A pair is
// published twice, with the same sequence: observed (the planar fields NaN) and complete.
struct PublishedMeasurement {
    std::uint64_t sequence = 0;  // +1 per pair or notice, from 1
    measure::Measurement m;
    bool fromPair = false;                         // false: no pair could be measured (a camera is down)
    std::int64_t leftIndex = 0, rightIndex = 0;    // the cameras' frame sequence numbers
    std::int64_t leftMonoNs = 0, rightMonoNs = 0;  // their capture timestamps
    // The left capture time on the wall clock (ns since 1970, UTC) when its timestamp is this
    // host's clock now (live cameras, the synthetic station, a replay at its recorded pace); 0
    // for a replay at max pace (recorded timestamps have no wall clock).
    std::int64_t leftUtcNs = 0;
    std::int64_t publishedMonoNs = 0;
    std::int64_t latencyNs = 0;  // capture of the later frame -> published
    bool cameraUp[2] = {false, false};
};

// When a sink is given a pair: Observed — as soon as the true diameter, the height and the
// validity are final (what the PLC acts on; the planar fields are NaN); Complete — once the
// planar branch has added diameterPlanarMm and Q_R (the CSV). Notices (a camera down) go to both.
enum class SinkTiming { Observed, Complete };

// Where measurements go (the CSV file, the Modbus registers, a test's memory). Called on the
// publish thread for every publication of its timing, in order; must not block for long.
class MeasurementSink {
  public:
    virtual ~MeasurementSink() = default;
    [[nodiscard]] virtual SinkTiming timing() const { return SinkTiming::Complete; }
    virtual void publish(const PublishedMeasurement& p) = 0;
};

// Whether a pair's measurement is published valid, judged once per pair on the publish thread
// before any sink sees it (the registers, the alarms, the latest measurement and the CSV then all
// agree): the sigma rule against the tolerance in force (PlcInterface). May only make a valid
// measurement not valid, with its reason; the pair's complete publication keeps that verdict.
class PublicationRule {
  public:
    virtual ~PublicationRule() = default;
    // True when it made `m` not valid. Must not block for long; allocates nothing.
    virtual bool refuse(measure::Measurement& m) = 0;
};

struct PipelineOptions {
    std::int64_t pairToleranceNs = 0;  // 0 = half the left camera's nominal frame period
    std::int64_t maxPairWaitNs = 0;    // 0 = four left frame periods
    int captureRingCapacity = 4;       // frames waiting between a capture stage and the pair stage
    // Pair jobs (bands, work buffers) preallocated: one per measuring stage and one waiting. More
    // would let pairs queue, and each queued pair adds its wait to the latency.
    int pairsInFlight = 4;
    int reconnectMinMs = 500;  // first retry after a camera is lost; doubles up to ...
    int reconnectMaxMs = 5000;
    int stallMinMs = 1000;  // a live camera silent for max(this, stallPeriods frames) is down
    int stallPeriods = 5;
    int waitTimeoutMs = 50;   // how long a stage sleeps before it looks at the stop flag
    int downPublishMs = 200;  // with a camera down, an invalid publication this often
};

// Threads, in the order beats() reports them.
enum class StageThread { CaptureLeft = 0, CaptureRight, Pair, Observe, Register, Fuse, Size, Publish };
inline constexpr int kThreadCount = 8;
[[nodiscard]] constexpr const char* threadName(int t) {
    constexpr const char* names[] = {"capture-left", "capture-right", "pair", "observe",
                                     "register",     "fuse",          "size", "publish"};
    return names[t];
}

class Pipeline {
  public:
    // The sources are its own from here on; the sinks and the rule (none: every measurement as
    // the engine made it) must outlive it.
    Pipeline(std::shared_ptr<const measure::MeasurementEngine> engine,
             std::array<io::FrameSourcePtr, 2> sources, const PipelineOptions& options,
             std::vector<MeasurementSink*> sinks, PublicationRule* rule = nullptr);
    ~Pipeline();
    Pipeline(const Pipeline&) = delete;
    Pipeline& operator=(const Pipeline&) = delete;

    void start();
    // Stops every thread (each sees the flag within waitTimeoutMs, a capture within its grab
    // timeout), closes the sources and joins. Idempotent.
    void stop();

    [[nodiscard]] PipelineStats stats() const;
    // Loop turns per thread: a thread that stops counting is stuck (the watchdog's evidence).
    [[nodiscard]] std::array<std::int64_t, kThreadCount> beats() const;
    // A finite source (replay once) has ended and every pair from it has been published.
    [[nodiscard]] bool finished() const;
    // Waits until finished() or the timeout; true when finished.
    [[nodiscard]] bool waitFinished(std::chrono::milliseconds timeout) const;

    // Another engine (a reloaded config) from the next pair on; a pair already in the stages
    // finishes with the engine it started with. Any thread.
    void setEngine(std::shared_ptr<const measure::MeasurementEngine> engine);

    // Test hook (fault injection for the watchdog): the named stage stops taking work for `ms`.
    void injectStall(StageThread thread, int ms);
    // Test hook: the named measuring stage (observe, register, fuse, size) fails on its next pair
    // as an OpenCV error inside the engine would.
    void injectError(StageThread thread);

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace hotgauge::pipeline
