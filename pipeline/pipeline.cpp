// The stage threads of the measuring pipeline and the hand-off between them.
//
// Ownership: a frame slot belongs to its camera's capture stage until pushed, then to the pair
// stage, then (inside a pair job) to the observe stage, and, when the planar branch runs, to the
// register stage, which releases it to its pool once the bands are resampled (the observe stage
// releases it itself otherwise). A pair job belongs to whichever stage popped it last, but for
// its `observed` copy, which the observe stage writes before handing the job on and the publish
// stage reads; the publish stage gives the job back to the pair stage through the free-job ring
// once its row is complete. Every hand-off is an SPSC ring.
#include "pipeline/pipeline.h"

#include <pthread.h>

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <ctime>
#include <mutex>

#include "core/check.h"
#include "core/measure/pairing.h"
#include "io/log.h"
#include "io/mono_clock.h"
#include "pipeline/frame_pool.h"
#include "pipeline/spsc_ring.h"

namespace hotgauge::pipeline {
namespace {

using io::monoNowNs;

// A skipped frame's reason without its numbers (file, frame index, size) is its cause: true the
// first time a cause is seen. Bounded: a source inventing causes cannot grow the list.
bool newSkipCause(std::vector<std::string>& seen, const std::string& detail) {
    std::string cause;
    for (char c : detail) {
        const bool digit = c >= '0' && c <= '9';
        if (!digit)
            cause += c;
        else if (cause.empty() || cause.back() != '#')
            cause += '#';
    }
    if (std::find(seen.begin(), seen.end(), cause) != seen.end() || seen.size() >= 32) return false;
    seen.push_back(cause);
    return true;
}

std::int64_t wallNowNs() {
    timespec ts{};
    ::clock_gettime(CLOCK_REALTIME, &ts);
    return ts.tv_sec * 1'000'000'000LL + ts.tv_nsec;
}

}  // namespace

struct Pipeline::Impl {
    // Nested, not in the anonymous namespace: GCC warns (-Wsubobject-linkage) in a unity build otherwise.
    struct PairJob {
        int slot[2] = {-1, -1};
        io::FrameInfo info[2];
        std::int64_t receivedMonoNs[2] = {0, 0};
        std::int64_t skewNs = 0;
        std::shared_ptr<const measure::MeasurementEngine> engine;  // the one the pair started with
        bool planar = false;            // the planar branch runs on this pair (its engine's option)
        measure::Measurement observed;  // what observePair made: the PLC's, copied before the planar steps
        measure::PairWork work;
        // Publish stage only: the publication's sequence, whether the planar branch is done, and
        // why the publication rule refused the pair (empty: it did not), for its complete row.
        std::uint64_t sequence = 0;
        bool complete = false;
        measure::ReasonText refusedBecause;
    };

    struct CameraState {
        std::atomic<bool> up{false};
        // Lost, or could not be opened: its partner's frames are then decided without waiting. Not
        // set while the camera is still being opened at start (a partner's first frames wait for it).
        std::atomic<bool> down{false};
        std::atomic<bool> ended{false};
        std::atomic<std::int64_t> frames{0}, droppedBySource{0}, droppedEvicted{0}, droppedNoBuffer{0},
            droppedBusy{0}, errorFrames{0}, unpaired{0}, reconnects{0}, losses{0};
        mutable std::mutex problemMutex;
        std::string lastProblem;
    };

    std::atomic<std::shared_ptr<const measure::MeasurementEngine>> engine;
    std::array<io::FrameSourcePtr, 2> sources;
    PipelineOptions opt;
    std::vector<MeasurementSink*> sinks;
    PublicationRule* rule = nullptr;
    std::shared_ptr<spdlog::logger> log = io::moduleLogger("pipeline");

    std::int64_t periodNs = 0, toleranceNs = 0, maxWaitNs = 0;
    std::unique_ptr<FramePool> pools[2];
    std::vector<PairJob> jobs;
    Waker pairWaker;
    SpscRing<int> captureRing[2];
    // pair -> observe -> (observed: publish) -> register -> fuse -> size -> (complete: publish).
    SpscRing<int> observeRing, observedRing, registerRing, fuseRing, sizeRing, publishRing, freeJobs;
    Waker publishWaker;  // the publish stage waits on observedRing and publishRing

    std::atomic<bool> running{false};
    std::atomic<bool> pairDone{false}, observeDone{false}, registerDone{false}, fuseDone{false},
        sizeDone{false}, finished{false};
    mutable std::mutex finishedMutex;
    mutable std::condition_variable finishedCv;
    std::vector<std::thread> threads;
    std::array<std::atomic<std::int64_t>, kThreadCount> beats{};
    std::array<std::atomic<std::int64_t>, kThreadCount> stallUntilNs{};
    std::array<std::atomic<bool>, kThreadCount> errorInjected{};

    CameraState cams[2];
    std::atomic<std::int64_t> pairs{0}, published{0}, valid{0}, stageErrors{0};
    SampleWindow stageTime[kStageCount], latency, completeLatency, pairSkew, publishInterval;
    std::mutex errorCausesMutex;
    std::vector<std::string> errorCauses;  // stage errors already logged at warning level

    Impl(std::shared_ptr<const measure::MeasurementEngine> e, std::array<io::FrameSourcePtr, 2> s,
         const PipelineOptions& o, std::vector<MeasurementSink*> sinkList, PublicationRule* publicationRule)
        : engine(std::move(e)),
          sources(std::move(s)),
          opt(o),
          sinks(std::move(sinkList)),
          rule(publicationRule),
          captureRing{SpscRing<int>(static_cast<size_t>(o.captureRingCapacity)),
                      SpscRing<int>(static_cast<size_t>(o.captureRingCapacity))},
          observeRing(static_cast<size_t>(o.pairsInFlight)),
          observedRing(static_cast<size_t>(o.pairsInFlight)),
          registerRing(static_cast<size_t>(o.pairsInFlight)),
          fuseRing(static_cast<size_t>(o.pairsInFlight)),
          sizeRing(static_cast<size_t>(o.pairsInFlight)),
          publishRing(static_cast<size_t>(o.pairsInFlight)),
          freeJobs(static_cast<size_t>(o.pairsInFlight)) {
        const io::FrameFormat f0 = sources[0]->format();
        periodNs = static_cast<std::int64_t>(1e9 / (f0.nominalFps > 0 ? f0.nominalFps : 30.0));
        toleranceNs = opt.pairToleranceNs > 0 ? opt.pairToleranceNs : periodNs / 2;
        maxWaitNs = opt.maxPairWaitNs > 0 ? opt.maxPairWaitNs : 4 * periodNs;
        // Enough buffers that a live camera never runs dry in normal running: its ring, the
        // frames the pairer may hold (the wait plus its look-ahead), one in the register stage.
        const int held = static_cast<int>(maxWaitNs / std::max<std::int64_t>(1, periodNs)) + 3;
        const int perCamera = std::min(FramePool::kMaxSlots, opt.captureRingCapacity + held + 2);
        for (int k = 0; k < 2; ++k) pools[k] = std::make_unique<FramePool>(sources[k]->format(), perCamera);
        jobs.resize(static_cast<size_t>(opt.pairsInFlight));
        for (int j = 0; j < opt.pairsInFlight; ++j) (void)freeJobs.tryPush(j);
        captureRing[0].shareWaker(pairWaker);
        captureRing[1].shareWaker(pairWaker);
        observedRing.shareWaker(publishWaker);
        publishRing.shareWaker(publishWaker);
        for (auto& b : beats) b.store(0);
        for (auto& s2 : stallUntilNs) s2.store(0);
        for (auto& flag : errorInjected) flag.store(false);
    }

    void beat(StageThread t) {
        const int i = static_cast<int>(t);
        beats[static_cast<size_t>(i)].fetch_add(1, std::memory_order_relaxed);
        // Test hook: a stalled stage sleeps without counting, as a stuck one would.
        while (running.load() && monoNowNs() < stallUntilNs[static_cast<size_t>(i)].load())
            std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }

    // Test hook: the stage's next step fails as an OpenCV error would.
    void throwIfInjected(StageThread t) {
        if (errorInjected[static_cast<size_t>(t)].exchange(false))
            throw cv::Exception(cv::Error::StsError, "an error injected by a test",
                                threadName(static_cast<int>(t)), __FILE__, __LINE__);
    }

    void sleepUnlessStopped(std::int64_t ns) {
        const std::int64_t until = monoNowNs() + ns;
        while (running.load() && monoNowNs() < until)
            std::this_thread::sleep_for(std::chrono::milliseconds(
                std::clamp<std::int64_t>((until - monoNowNs()) / 1'000'000, 1, opt.waitTimeoutMs)));
    }

    void setProblem(int k, const std::string& why) {
        std::lock_guard<std::mutex> lock(cams[k].problemMutex);
        cams[k].lastProblem = why;
    }

    void cameraDown(int k, const std::string& why) {
        io::FrameSource& src = *sources[static_cast<size_t>(k)];
        cams[k].down.store(true);
        if (cams[k].up.exchange(false)) {
            ++cams[k].losses;
            log->warn("{} lost: {}; measurements are not valid until it is back", src.name(), why);
        }
        setProblem(k, why);
        if (src.isOpen()) src.close();
    }

    // ---- capture: never blocks on downstream when the source is live ---------------------------
    // One capture thread's state (nested: see PairJob).
    struct CaptureState {
        int k = 0;
        io::FrameSource* src = nullptr;
        io::FrameFormat fmt;
        std::int64_t stallNs = 0;  // a live camera silent this long is down
        int grabTimeoutMs = 0;
        cv::Mat scratch;  // a frame with no free buffer goes here and is dropped
        std::int64_t backoffMs = 0, nextOpenNs = 0, lastFrameNs = 0;
        bool everOpened = false, failingToOpen = false;
        std::string detail;
        std::vector<std::string> skipCauses;  // why frames were skipped, as newSkipCause keeps them
    };

    CaptureState captureState(int k) {
        CaptureState c;
        c.k = k;
        c.src = sources[static_cast<size_t>(k)].get();
        c.fmt = c.src->format();
        const std::int64_t period =
            static_cast<std::int64_t>(1e9 / (c.fmt.nominalFps > 0 ? c.fmt.nominalFps : 30.0));
        c.stallNs = std::max<std::int64_t>(opt.stallMinMs * 1'000'000LL, opt.stallPeriods * period);
        c.grabTimeoutMs = static_cast<int>(std::min<std::int64_t>(100, c.stallNs / 1'000'000));
        c.scratch = cv::Mat::zeros(c.fmt.size, c.fmt.type);  // written now, as the pool's slots
        c.backoffMs = opt.reconnectMinMs;
        c.lastFrameNs = monoNowNs();
        return c;
    }

    // Opens the source when its retry time has come; true when it is open.
    bool openWhenDue(CaptureState& c) {
        io::FrameSource& src = *c.src;
        const std::int64_t now = monoNowNs();
        if (now < c.nextOpenNs) {
            sleepUnlessStopped(std::min<std::int64_t>(c.nextOpenNs - now, opt.waitTimeoutMs * 1'000'000LL));
            return false;
        }
        if (const std::string err = src.open(); !err.empty()) {
            // Said once per outage, not once per retry.
            if (!c.failingToOpen)
                log->warn("{} cannot be opened: {}; retrying every {} to {} s", src.name(), err,
                          opt.reconnectMinMs / 1000.0, opt.reconnectMaxMs / 1000.0);
            c.failingToOpen = true;
            setProblem(c.k, err);
            cams[c.k].up.store(false);
            cams[c.k].down.store(true);
            c.nextOpenNs = monoNowNs() + c.backoffMs * 1'000'000LL;
            c.backoffMs = std::min<std::int64_t>(2 * c.backoffMs, opt.reconnectMaxMs);
            return false;
        }
        if (c.everOpened) {
            ++cams[c.k].reconnects;
            log->info("{} is back", src.name());
        } else {
            log->info("{} streaming {}x{} {} at {:.1f} Hz", src.name(), c.fmt.size.width, c.fmt.size.height,
                      c.fmt.type == CV_16UC1 ? "16-bit" : "8-bit", c.fmt.nominalFps);
        }
        c.everOpened = true;
        c.failingToOpen = false;
        c.backoffMs = opt.reconnectMinMs;
        c.lastFrameNs = monoNowNs();
        cams[c.k].down.store(false);
        cams[c.k].up.store(true);
        setProblem(c.k, "");
        return true;
    }

    // A grabbed frame to the pair stage: a live camera evicts the oldest waiting frame when the
    // ring is full, a replay waits for room.
    void handOn(CaptureState& c, std::optional<int> slot, const io::FrameInfo& info) {
        FramePool& pool = *pools[c.k];
        SpscRing<int>& out = captureRing[c.k];
        const std::int64_t now = monoNowNs();
        c.lastFrameNs = now;
        if (!slot) {
            ++cams[c.k].droppedNoBuffer;
            return;
        }
        FrameSlot& fs = pool.slot(*slot);
        fs.info = info;
        fs.receivedMonoNs = now;
        ++cams[c.k].frames;
        if (c.fmt.live) {
            if (const auto evicted = out.pushEvictOldest(*slot)) {
                pool.release(*evicted);
                ++cams[c.k].droppedEvicted;
            }
            return;
        }
        while (!out.tryPush(*slot)) {
            if (!running.load()) {
                pool.release(*slot);
                return;
            }
            std::this_thread::sleep_for(std::chrono::milliseconds(1));
        }
    }

    // Said once per cause (a camera sending broken frames would flood the log), the rest at
    // debug; every one is counted (errorFrames).
    void logSkipped(CaptureState& c) {
        if (newSkipCause(c.skipCauses, c.detail))
            log->warn(
                "{}: frame skipped, counted as an error frame: {} (further frames skipped for this cause are "
                "logged at debug level)",
                c.src->name(), c.detail);
        else
            log->debug("{}: frame skipped: {}", c.src->name(), c.detail);
    }

    // One grab and what follows from its status; false at the end of a recording.
    bool grabOnce(CaptureState& c) {
        io::FrameSource& src = *c.src;
        FramePool& pool = *pools[c.k];
        std::optional<int> slot = pool.acquire();
        if (!slot && !c.fmt.live) {  // a replay can wait for a buffer
            std::this_thread::sleep_for(std::chrono::milliseconds(1));
            return true;
        }
        io::FrameInfo info;
        const io::GrabStatus st =
            src.grab(slot ? pool.slot(*slot).image : c.scratch, info, c.grabTimeoutMs, c.detail);
        const io::FrameSourceCounters sc = src.counters();
        cams[c.k].droppedBySource.store(sc.droppedFrames);
        cams[c.k].errorFrames.store(sc.errorFrames);
        if (st != io::GrabStatus::Frame && slot) pool.release(*slot);
        switch (st) {
            case io::GrabStatus::Frame:
                handOn(c, slot, info);
                break;
            case io::GrabStatus::Timeout:
                if (c.fmt.live && monoNowNs() - c.lastFrameNs > c.stallNs) {
                    char why[96];
                    std::snprintf(why, sizeof why, "no frame for %.1f s",
                                  (monoNowNs() - c.lastFrameNs) * 1e-9);
                    cameraDown(c.k, why);
                    c.nextOpenNs = monoNowNs() + c.backoffMs * 1'000'000LL;
                }
                break;
            case io::GrabStatus::Skipped:
                logSkipped(c);
                break;
            case io::GrabStatus::Lost:
                cameraDown(c.k, c.detail.empty() ? "the device is gone" : c.detail);
                c.nextOpenNs = monoNowNs() + c.backoffMs * 1'000'000LL;
                break;
            case io::GrabStatus::End:
                log->info("{}: end of the recording", src.name());
                cams[c.k].ended.store(true);
                pairWaker.notify();
                return false;
        }
        return true;
    }

    void capture(int k) {
        const StageThread me = k == 0 ? StageThread::CaptureLeft : StageThread::CaptureRight;
        CaptureState c = captureState(k);
        while (running.load()) {
            beat(me);
            if (!c.src->isOpen() && !openWhenDue(c)) continue;
            if (!grabOnce(c)) break;
        }
        if (c.src->isOpen()) c.src->close();
    }

    // ---- pair ----------------------------------------------------------------------------------
    [[nodiscard]] std::optional<int> takeJob() {
        while (running.load()) {
            if (auto j = freeJobs.popWait(std::chrono::milliseconds(opt.waitTimeoutMs))) return j;
            beat(StageThread::Pair);
        }
        return std::nullopt;
    }

    // Live cameras: a pair that finds every job busy is dropped, not queued — the next one is
    // fresher, and queueing would only add its wait to the latency. A replay at max pace waits.
    // False when stopping.
    bool sendPair(const measure::FramePair& p, bool live) {
        const std::optional<int> j = live ? freeJobs.tryPop() : takeJob();
        if (!j) {
            pools[0]->release(static_cast<int>(p.left.position));
            pools[1]->release(static_cast<int>(p.right.position));
            if (!live) return false;
            ++cams[0].droppedBusy;
            ++cams[1].droppedBusy;
            return true;
        }
        PairJob& job = jobs[static_cast<size_t>(*j)];
        const measure::StampRef* refs[2] = {&p.left, &p.right};
        for (int k = 0; k < 2; ++k) {
            job.slot[k] = static_cast<int>(refs[k]->position);
            const FrameSlot& fs = pools[k]->slot(job.slot[k]);
            job.info[k] = fs.info;
            job.receivedMonoNs[k] = fs.receivedMonoNs;
        }
        job.skewNs = p.skewNs();
        pairSkew.add(std::llabs(job.skewNs));
        ++pairs;
        pushJob(observeRing, *j);
        return true;
    }

    void pair() {
        // Frames of a camera come a period apart; half of one is a safe least interval (timestamp
        // jitter is a fraction of a millisecond).
        measure::Pairer pairer(toleranceNs, periodNs / 2);
        const bool live = sources[0]->format().live && sources[1]->format().live;
        pairer.onUnpaired([this](int side, const measure::StampRef& s) {
            pools[side]->release(static_cast<int>(s.position));
            ++cams[side].unpaired;
        });
        bool ended[2] = {false, false};
        while (running.load()) {
            beat(StageThread::Pair);
            bool any = false;
            for (int k = 0; k < 2; ++k) {
                // Read before the ring is emptied: once it is set, the camera's last frame is in the ring.
                const bool endedNow = cams[k].ended.load();
                while (auto slot = captureRing[k].tryPop()) {
                    const FrameSlot& fs = pools[k]->slot(*slot);
                    const measure::StampRef ref{fs.info.monoNs, fs.info.sequence, *slot};
                    if (k == 0)
                        pairer.pushLeft(ref);
                    else
                        pairer.pushRight(ref);
                    any = true;
                }
                if (endedNow && !ended[k]) pairer.markEnded(k);
                ended[k] = endedNow;
            }
            // A camera that is down delivers nothing: the other's frames are decided now.
            const bool oneDown = cams[0].down.load() || cams[1].down.load();
            // Every pair whose frames are here first: while the stage waited for a free job, both
            // rings filled, and expiring before pairing dropped frames whose partners had come.
            while (auto p = pairer.next(oneDown)) {
                if (!sendPair(*p, live)) return;
            }
            // Only live cameras expire: a replay at max pace delivers every frame, later but
            // surely, and its end is known (markEnded), so waiting loses nothing.
            if (live) {
                pairer.expire(maxWaitNs);
                while (auto p = pairer.next(oneDown))
                    if (!sendPair(*p, live)) return;
            }
            if (ended[0] && ended[1]) {
                while (auto p = pairer.next(true))
                    if (!sendPair(*p, live)) return;
                pairDone.store(true);
                observeRing.notify();
                return;
            }
            if (!any)
                pairWaker.wait(std::chrono::milliseconds(opt.waitTimeoutMs), [this] {
                    return !captureRing[0].empty() || !captureRing[1].empty() || !running.load();
                });
        }
    }

    // Every ring between stages holds at most every job there is, so a push never fails; one that
    // did would lose a pair and its frames.
    static void pushJob(SpscRing<int>& ring, int j) {
        const bool pushed = ring.tryPush(j);
        HG_ASSERT(pushed, "a pipeline ring overflowed: more jobs than pairsInFlight");
    }

    // An OpenCV error inside a step (a bug or a frame no check foresaw) must not end the stage's
    // thread, which would stop the gauge: the pair is refused (or, after the PLC has its value, its
    // planar fields are NaN), counted, and each cause logged once at warning level.
    void stageError(PairJob& job, const char* stage, const std::exception& e) {
        ++stageErrors;
        std::string cause = e.what();
        bool first;
        {
            std::lock_guard<std::mutex> lock(errorCausesMutex);
            first = newSkipCause(errorCauses, cause);
        }
        if (first)
            log->warn(
                "{} stage: pair (left frame {}) not measured: {} (counted; further errors of this cause "
                "are logged at debug level)",
                stage, job.info[0].sequence, cause);
        else
            log->debug("{} stage: pair (left frame {}) not measured: {}", stage, job.info[0].sequence, cause);
    }

    // ---- observe, register, fuse, size: one step of the engine each ---------------------------
    // `step` measures the job and returns the ring it goes to next (or nullptr: handed on already).
    template <class Step>
    void runStep(StageThread me, Stage stage, SpscRing<int>& in, std::atomic<bool>& upstreamDone,
                 std::atomic<bool>& done, std::initializer_list<SpscRing<int>*> downstream, Step step) {
        while (running.load()) {
            beat(me);
            const std::optional<int> j = in.popWait(std::chrono::milliseconds(opt.waitTimeoutMs));
            if (!j) {
                if (upstreamDone.load() && in.empty()) {
                    done.store(true);
                    for (SpscRing<int>* r : downstream) r->notify();
                    return;
                }
                continue;
            }
            const auto t0 = std::chrono::steady_clock::now();
            SpscRing<int>* next = step(jobs[static_cast<size_t>(*j)]);
            stageTime[static_cast<int>(stage)].add(
                std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - t0)
                    .count());
            if (next) pushJob(*next, *j);
        }
    }

    void releaseFrames(PairJob& job) {
        for (int k = 0; k < 2; ++k) pools[k]->release(job.slot[k]);
    }

    // What the PLC reads; published as soon as it is known. The planar branch then runs behind it
    // on the same job (its frames are its last use), unless the engine has it off.
    void observeStage() {
        measure::TrackState track;  // its bar part: this thread's alone, the pairs come in order
        runStep(StageThread::Observe, Stage::Observe, observeRing, pairDone, observeDone,
                {&observedRing, &registerRing}, [&](PairJob& job) -> SpscRing<int>* {
                    job.engine = engine.load();
                    job.planar = job.engine->planarEnabled();
                    const cv::Mat& left = pools[0]->slot(job.slot[0]).image;
                    const cv::Mat& right = pools[1]->slot(job.slot[1]).image;
                    try {
                        throwIfInjected(StageThread::Observe);
                        job.engine->observePair(left, right, track, job.work);
                    } catch (const cv::Exception& e) {
                        stageError(job, "observe", e);
                        job.work.m = measure::Measurement{};
                        job.work.m.invalidReason.assign("the measurement failed: ", e.what());
                        job.work.finished = true;
                        track = measure::TrackState{};
                    }
                    job.observed = job.work.m;
                    if (!job.planar) releaseFrames(job);
                    const bool planar = job.planar;  // the job is the publish stage's from the push on
                    pushJob(observedRing, static_cast<int>(&job - jobs.data()));
                    return planar ? &registerRing : nullptr;
                });
    }
    // The planar branch: the fields it adds are NaN when a step fails.
    void planarError(PairJob& job, const char* stage, const std::exception& e) {
        stageError(job, stage, e);
        measure::Measurement& m = job.work.m;
        m.diameterPlanarMm = m.qr = m.lambda = m.registrationHeightMm = std::nan("");
        job.work.finished = true;
    }
    // One planar step on the job, an OpenCV error in it caught here; the ring the job goes to next.
    template <class Step>
    SpscRing<int>* planarStep(PairJob& job, StageThread me, SpscRing<int>& next, Step step) {
        try {
            throwIfInjected(me);
            step();
        } catch (const cv::Exception& e) {
            planarError(job, threadName(static_cast<int>(me)), e);
        }
        return &next;
    }
    void registerStage() {
        measure::BoardTrack track;  // this thread's alone, as the observe stage's bar track
        runStep(StageThread::Register, Stage::Register, registerRing, observeDone, registerDone, {&fuseRing},
                [&](PairJob& job) {
                    SpscRing<int>* next = planarStep(job, StageThread::Register, fuseRing, [&] {
                        job.engine->registerBand(pools[0]->slot(job.slot[0]).image,
                                                 pools[1]->slot(job.slot[1]).image, track, job.work);
                    });
                    releaseFrames(job);
                    return next;
                });
    }
    void fuseStage() {
        runStep(
            StageThread::Fuse, Stage::Fuse, fuseRing, registerDone, fuseDone, {&sizeRing}, [&](PairJob& job) {
                return planarStep(job, StageThread::Fuse, sizeRing, [&] { job.engine->fusePair(job.work); });
            });
    }
    void sizeStage() {
        runStep(StageThread::Size, Stage::Size, sizeRing, fuseDone, sizeDone, {&publishRing},
                [&](PairJob& job) {
                    return planarStep(job, StageThread::Size, publishRing,
                                      [&] { job.engine->sizePair(job.work); });
                });
    }

    // ---- publish -------------------------------------------------------------------------------
    // Each pair is published twice: to the Observed sinks (the registers) as soon as observePair
    // is done, then to the Complete sinks (the CSV) with the planar fields, in pair order (a pair
    // without the planar branch is complete at once, and waits for the ones before it).
    std::uint64_t sequence = 0;
    std::int64_t lastPublishNs = 0, lastPairPublishNs = 0;
    std::vector<int> pending;  // observed, not yet complete, in pair order (capacity pairsInFlight)
    size_t pendingHead = 0, pendingCount = 0;
    bool liveCamera[2] = {false, false};  // its timestamps are this host's clock now

    void emit(PublishedMeasurement& p, bool observed, bool complete) {
        for (MeasurementSink* s : sinks) {
            const bool wants = s->timing() == SinkTiming::Observed ? observed : complete;
            if (wants) s->publish(p);
        }
    }

    // A camera-down notice: every sink, at once.
    void emitNotice(PublishedMeasurement& p) {
        p.sequence = ++sequence;
        p.cameraUp[0] = cams[0].up.load();
        p.cameraUp[1] = cams[1].up.load();
        emit(p, true, true);
        ++published;
        lastPublishNs = p.publishedMonoNs;
    }

    PublishedMeasurement pairPublication(const PairJob& job, const measure::Measurement& m,
                                         std::int64_t now) {
        PublishedMeasurement p;
        p.sequence = job.sequence;
        p.m = m;
        p.fromPair = true;
        p.leftIndex = job.info[0].sequence;
        p.rightIndex = job.info[1].sequence;
        p.leftMonoNs = job.info[0].monoNs;
        p.rightMonoNs = job.info[1].monoNs;
        p.leftUtcNs = liveCamera[0] ? wallNowNs() - (now - job.info[0].monoNs) : 0;
        p.publishedMonoNs = now;
        // From the capture timestamp when it is this host's clock now, else from arrival.
        std::int64_t captured = 0;
        for (int k = 0; k < 2; ++k)
            captured = std::max(captured, liveCamera[k] ? job.info[k].monoNs : job.receivedMonoNs[k]);
        p.latencyNs = now - captured;
        p.cameraUp[0] = cams[0].up.load();
        p.cameraUp[1] = cams[1].up.load();
        return p;
    }

    void publishObserved(int j) {
        PairJob& job = jobs[static_cast<size_t>(j)];
        const std::int64_t now = monoNowNs();
        job.sequence = ++sequence;
        job.complete = !job.planar;
        measure::Measurement m = job.observed;
        if (job.planar)  // not known yet: the planar branch adds them to the CSV row
            m.diameterPlanarMm = m.qr = m.lambda = m.registrationHeightMm = std::nan("");
        // Judged once, with the tolerance in force now; the complete row keeps the verdict.
        job.refusedBecause.clear();
        if (rule && rule->refuse(m)) job.refusedBecause = m.invalidReason.view();
        PublishedMeasurement p = pairPublication(job, m, now);
        latency.add(p.latencyNs);
        if (lastPairPublishNs) publishInterval.add(now - lastPairPublishNs);
        lastPairPublishNs = now;
        emit(p, true, false);
        ++published;
        if (p.m.valid) ++valid;
        lastPublishNs = now;
        pending[(pendingHead + pendingCount++) % pending.size()] = j;
    }

    // The oldest pairs whose planar branch is done, in order; their jobs go back to the pair stage.
    void publishCompleted() {
        while (pendingCount) {
            const int j = pending[pendingHead];
            PairJob& job = jobs[static_cast<size_t>(j)];
            if (!job.complete) return;
            pendingHead = (pendingHead + 1) % pending.size(), --pendingCount;
            PublishedMeasurement p = pairPublication(job, job.work.m, monoNowNs());
            if (!job.refusedBecause.empty()) {
                p.m.valid = false;
                p.m.invalidReason = job.refusedBecause.view();
            }
            completeLatency.add(p.latencyNs);
            emit(p, false, true);
            job.complete = false;
            pushJob(freeJobs, j);
        }
    }

    // True when something was published.
    bool publishReady() {
        bool any = false;
        while (auto j = observedRing.tryPop()) publishObserved(*j), any = true;
        while (auto j = publishRing.tryPop()) {
            // Its observed publication came before it through the observe stage: take it first.
            while (auto o = observedRing.tryPop()) publishObserved(*o);
            jobs[static_cast<size_t>(*j)].complete = true;
            any = true;
        }
        publishCompleted();
        return any;
    }

    // No pairs because a camera is down: say so, so nobody takes an old value for a current one.
    void noticeCameraDown(std::int64_t now) {
        const bool down = !cams[0].up.load() || !cams[1].up.load();
        if (down && !(cams[0].ended.load() || cams[1].ended.load()) &&
            now - lastPublishNs >= opt.downPublishMs * 1'000'000LL) {
            PublishedMeasurement p;
            p.fromPair = false;
            p.m.invalidReason = !cams[0].up.load() ? "left camera is down" : "right camera is down";
            p.publishedMonoNs = now;
            emitNotice(p);
        }
    }

    void publishStage() {
        pending.assign(jobs.size(), -1);
        liveCamera[0] = sources[0]->format().live;
        liveCamera[1] = sources[1]->format().live;
        // The cameras have downPublishMs to come up before a first notice says one is down.
        lastPublishNs = monoNowNs();
        while (running.load()) {
            beat(StageThread::Publish);
            // Read first: once set, every job has been pushed to the rings read below.
            const bool upstreamDone = sizeDone.load();
            const auto t0 = std::chrono::steady_clock::now();
            if (publishReady()) {
                stageTime[static_cast<int>(Stage::Publish)].add(
                    std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() -
                                                                         t0)
                        .count());
                continue;
            }
            if (upstreamDone && observedRing.empty() && publishRing.empty() && !pendingCount) {
                finished.store(true);
                std::lock_guard<std::mutex> lock(finishedMutex);
                finishedCv.notify_all();
                return;
            }
            noticeCameraDown(monoNowNs());
            publishWaker.wait(std::chrono::milliseconds(opt.waitTimeoutMs), [this] {
                return !observedRing.empty() || !publishRing.empty() || !running.load();
            });
        }
    }
};

Pipeline::Pipeline(std::shared_ptr<const measure::MeasurementEngine> engine,
                   std::array<io::FrameSourcePtr, 2> sources, const PipelineOptions& options,
                   std::vector<MeasurementSink*> sinks, PublicationRule* rule)
    : impl_(std::make_unique<Impl>(std::move(engine), std::move(sources), options, std::move(sinks), rule)) {}

void Pipeline::setEngine(std::shared_ptr<const measure::MeasurementEngine> engine) {
    impl_->engine.store(std::move(engine));
}

Pipeline::~Pipeline() { stop(); }

void Pipeline::start() {
    Impl& d = *impl_;
    if (d.running.exchange(true)) return;
    // Each thread named after its stage (≤ 15 characters): `top -H -p PID`, `ps -L` and gdb show
    // which stage is busy.
    auto run = [&d](const char* name, auto stage) {
        d.threads.emplace_back([name, stage] {
            ::pthread_setname_np(::pthread_self(), name);
            stage();
        });
    };
    run("hg-capture-L", [&d] { d.capture(0); });
    run("hg-capture-R", [&d] { d.capture(1); });
    run("hg-pair", [&d] { d.pair(); });
    run("hg-observe", [&d] { d.observeStage(); });
    run("hg-register", [&d] { d.registerStage(); });
    run("hg-fuse", [&d] { d.fuseStage(); });
    run("hg-size", [&d] { d.sizeStage(); });
    run("hg-publish", [&d] { d.publishStage(); });
}

void Pipeline::stop() {
    Impl& d = *impl_;
    if (!d.running.exchange(false)) {
        for (std::thread& t : d.threads)
            if (t.joinable()) t.join();
        return;
    }
    d.pairWaker.notify();
    for (SpscRing<int>* r :
         {&d.observeRing, &d.registerRing, &d.fuseRing, &d.sizeRing, &d.publishRing, &d.freeJobs})
        r->notify();
    for (std::thread& t : d.threads)
        if (t.joinable()) t.join();
    d.threads.clear();
    std::lock_guard<std::mutex> lock(d.finishedMutex);
    d.finishedCv.notify_all();
}

PipelineStats Pipeline::stats() const {
    const Impl& d = *impl_;
    PipelineStats s;
    for (int k = 0; k < 2; ++k) {
        const Impl::CameraState& c = d.cams[k];
        CameraHealth& h = s.camera[k];
        h.name = d.sources[static_cast<size_t>(k)]->name();
        h.up = c.up.load();
        h.frames = c.frames.load();
        h.droppedBySource = c.droppedBySource.load();
        h.droppedEvicted = c.droppedEvicted.load();
        h.droppedNoBuffer = c.droppedNoBuffer.load();
        h.droppedBusy = c.droppedBusy.load();
        h.dropped = h.droppedBySource + h.droppedEvicted + h.droppedNoBuffer + h.droppedBusy;
        h.errorFrames = c.errorFrames.load();
        h.unpaired = c.unpaired.load();
        h.reconnects = c.reconnects.load();
        h.losses = c.losses.load();
        std::lock_guard<std::mutex> lock(c.problemMutex);
        h.lastProblem = c.lastProblem;
    }
    s.pairs = d.pairs.load();
    s.published = d.published.load();
    s.valid = d.valid.load();
    for (int i = 0; i < kStageCount; ++i) s.stage[i] = d.stageTime[i].summary();
    s.latency = d.latency.summary();
    s.completeLatency = d.completeLatency.summary();
    s.stageErrors = d.stageErrors.load();
    s.pairSkew = d.pairSkew.summary();
    s.queueDepth[0] = d.captureRing[0].size();
    s.queueDepth[1] = d.captureRing[1].size();
    s.queueDepth[2] = d.observeRing.size();
    s.queueDepth[3] = d.registerRing.size();
    s.queueDepth[4] = d.fuseRing.size();
    s.queueDepth[5] = d.sizeRing.size();
    s.queueDepth[6] = d.publishRing.size() + d.observedRing.size();
    const WindowSummary iv = d.publishInterval.summary();
    s.pairRateHz = iv.count && iv.meanMs > 0 ? 1000.0 / iv.meanMs : 0.0;
    s.finished = d.finished.load();
    return s;
}

std::array<std::int64_t, kThreadCount> Pipeline::beats() const {
    std::array<std::int64_t, kThreadCount> b{};
    for (int i = 0; i < kThreadCount; ++i)
        b[static_cast<size_t>(i)] = impl_->beats[static_cast<size_t>(i)].load();
    return b;
}

bool Pipeline::finished() const { return impl_->finished.load(); }

bool Pipeline::waitFinished(std::chrono::milliseconds timeout) const {
    const Impl& d = *impl_;
    std::unique_lock<std::mutex> lock(d.finishedMutex);
    return d.finishedCv.wait_for(lock, timeout, [&d] { return d.finished.load() || !d.running.load(); }) &&
           d.finished.load();
}

void Pipeline::injectError(StageThread thread) {
    impl_->errorInjected[static_cast<size_t>(thread)].store(true);
}

void Pipeline::injectStall(StageThread thread, int ms) {
    impl_->stallUntilNs[static_cast<size_t>(thread)].store(monoNowNs() + ms * 1'000'000LL);
}

}  // namespace hotgauge::pipeline
