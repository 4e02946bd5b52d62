// Live rendering of the synthetic station through the FrameSource interface.
#include "io/synthetic_source.h"

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <ctime>
#include <memory>
#include <mutex>
#include <thread>

#include "core/synth/renderer.h"
#include "io/mono_clock.h"

namespace hotgauge::io {
namespace {

// The left camera leads: it takes the frame due now (skipping what rendering missed) and the
// right one renders the same frame numbers, so the two stay pairable however slow rendering is
// (each choosing by the clock alone, they drifted a frame apart and nothing paired).
struct SharedClock {
    std::mutex mutex;
    std::condition_variable cv;
    std::int64_t epochNs = 0;     // CLOCK_MONOTONIC of the scene's time 0 (the first left exposure)
    std::int64_t leftIndex = -1;  // the newest frame the left camera has taken
};

class SyntheticSource final : public FrameSource {
  public:
    SyntheticSource(const SceneSpec& scene, Side side, std::shared_ptr<SharedClock> clock)
        : scene_(scene), side_(side), clock_(std::move(clock)) {
        const SynthCameraSpec& cam = side == Side::Left ? scene.left : scene.right;
        format_ = FrameFormat{{cam.widthPx, cam.heightPx},
                              scene.sensor.bitDepth == 16 ? CV_16UC1 : CV_8UC1,
                              scene.timing.fps > 0 ? scene.timing.fps : 30.0,
                              true};
        periodS_ = 1.0 / format_.nominalFps;
    }

    std::string name() const override { return std::string("synthetic[") + sideName(side_) + "]"; }
    FrameFormat format() const override { return format_; }
    bool isOpen() const override { return open_; }
    FrameSourceCounters counters() const override { return counters_; }

    std::string open() override {
        if (!renderer_) renderer_ = std::make_unique<synth::Renderer>(scene_);  // built once: ray tables
        {
            std::lock_guard<std::mutex> lock(clock_->mutex);
            if (!clock_->epochNs) clock_->epochNs = monoNowNs() + 100'000'000;
        }
        next_ = -1;
        open_ = true;
        ++counters_.opens;
        return {};
    }
    void close() override { open_ = false; }

    GrabStatus grab(cv::Mat& out, FrameInfo& info, int timeoutMs, std::string&) override {
        const std::int64_t epoch = clock_->epochNs;
        std::int64_t k = 0;
        if (side_ == Side::Left) {
            // The newest frame already exposed, or the next one when that was delivered.
            k = frameAtOrBefore(monoNowNs() - epoch);
            if (k <= next_) k = next_ + 1;
            std::lock_guard<std::mutex> lock(clock_->mutex);
            clock_->leftIndex = k;
            clock_->cv.notify_all();
        } else {
            std::unique_lock<std::mutex> lock(clock_->mutex);
            if (!clock_->cv.wait_for(lock, std::chrono::milliseconds(timeoutMs),
                                     [&] { return clock_->leftIndex > next_; }))
                return GrabStatus::Timeout;
            k = clock_->leftIndex;
        }
        const std::int64_t now = monoNowNs();
        const std::int64_t dueNs = epoch + static_cast<std::int64_t>(std::llround(exposureOf(k) * 1e9));
        if (dueNs - now > timeoutMs * 1'000'000LL) {
            std::this_thread::sleep_for(std::chrono::milliseconds(timeoutMs));
            return GrabStatus::Timeout;
        }
        if (dueNs > now) std::this_thread::sleep_for(std::chrono::nanoseconds(dueNs - now));
        if (next_ >= 0 && k > next_ + 1) counters_.droppedFrames += k - next_ - 1;
        next_ = k;
        synth::FrameTime ft;
        ft.index = k;
        ft.exposureS = exposureOf(k);
        ft.monoNs = dueNs;
        const cv::Mat img = renderer_->frame(side_, ft);
        img.copyTo(out);  // same size and type: no reallocation
        info.sequence = k;
        info.monoNs = dueNs;
        ++counters_.frames;
        return GrabStatus::Frame;
    }

  private:
    // Scene time of frame k of this camera (the timing model of synth::frameSchedule, endless).
    [[nodiscard]] double exposureOf(std::int64_t k) const {
        const TimingSpec& tm = scene_.timing;
        const double kk = static_cast<double>(k);
        return side_ == Side::Left
                   ? kk * periodS_
                   : tm.rightOffsetMs * 1e-3 + kk * periodS_ * (1.0 + tm.rightDriftPpm * 1e-6);
    }
    [[nodiscard]] std::int64_t frameAtOrBefore(std::int64_t sinceEpochNs) const {
        const TimingSpec& tm = scene_.timing;
        double t = static_cast<double>(sinceEpochNs) * 1e-9;
        if (side_ == Side::Right) t = (t - tm.rightOffsetMs * 1e-3) / (1.0 + tm.rightDriftPpm * 1e-6);
        return t < 0 ? 0 : static_cast<std::int64_t>(std::floor(t / periodS_));
    }

    SceneSpec scene_;
    Side side_;
    std::shared_ptr<SharedClock> clock_;
    FrameFormat format_;
    double periodS_ = 1.0 / 30.0;
    std::unique_ptr<synth::Renderer> renderer_;
    bool open_ = false;
    std::int64_t next_ = -1;  // last frame index delivered
    FrameSourceCounters counters_;
};

}  // namespace

void makeSyntheticSources(const SceneSpec& scene, FrameSourcePtr& left, FrameSourcePtr& right) {
    auto clock = std::make_shared<SharedClock>();
    left = std::make_unique<SyntheticSource>(scene, Side::Left, clock);
    right = std::make_unique<SyntheticSource>(scene, Side::Right, clock);
}

}  // namespace hotgauge::io
