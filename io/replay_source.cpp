// Replay of a recording through the FrameSource interface.
#include "io/replay_source.h"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <ctime>
#include <limits>
#include <mutex>
#include <thread>
#include <vector>

#include "core/image_util.h"
#include "io/mono_clock.h"
#include "io/recording.h"

namespace hotgauge::io {
namespace {

constexpr std::int64_t kNever = std::numeric_limits<std::int64_t>::max();

}  // namespace

// What both cameras' sources share: the timestamps, the replay's epoch and, at max pace, each
// side's next timestamp, so the two deliver in the recording's global time order.
class ReplayRecording {
  public:
    ReplayOptions opt;
    std::vector<FrameStamp> stamps[2];
    std::vector<cv::Mat> preloaded[2];
    FrameFormat format[2];
    std::int64_t firstNs = 0;  // earliest stamp of either camera
    std::int64_t spanNs = 0;   // one pass: last stamp - first stamp + one period
    std::mutex mutex;
    std::condition_variable cv;
    std::int64_t epochNs = 0;  // CLOCK_MONOTONIC at which firstNs is replayed (recorded pace)
    std::int64_t nextNs[2] = {kNever, kNever};  // max pace: each side's next stamp (kNever: ended or closed)
};

namespace {

class ReplaySource final : public FrameSource {
  public:
    ReplaySource(std::shared_ptr<ReplayRecording> rec, Side side)
        : rec_(std::move(rec)), side_(side), k_(sideIndex(side)) {}

    std::string name() const override { return "replay:" + rec_->opt.dir + "[" + sideName(side_) + "]"; }
    FrameFormat format() const override { return rec_->format[k_]; }
    bool isOpen() const override { return open_; }
    FrameSourceCounters counters() const override { return counters_; }

    std::string open() override {
        if (open_) return {};
        if (readers_.empty() && !rec_->opt.preload) {
            readers_.emplace_back(std::make_unique<RecordingReader>());
            if (std::string err = readers_[0]->open(rec_->opt.dir); !err.empty()) {
                readers_.clear();
                return err;
            }
        }
        {
            std::lock_guard<std::mutex> lock(rec_->mutex);
            // The first side to open starts the replay's clock; the other shares it.
            if (!rec_->epochNs) rec_->epochNs = monoNowNs() + 50'000'000;
        }
        pos_ = 0;
        pass_ = 0;
        publishNext();
        open_ = true;
        ++counters_.opens;
        return {};
    }

    void close() override {
        open_ = false;
        std::lock_guard<std::mutex> lock(rec_->mutex);
        rec_->nextNs[k_] = kNever;
        rec_->cv.notify_all();
    }

    GrabStatus grab(cv::Mat& out, FrameInfo& info, int timeoutMs, std::string& detail) override {
        const std::vector<FrameStamp>& st = rec_->stamps[k_];
        if (pos_ >= st.size()) {
            if (!rec_->opt.loop) return GrabStatus::End;
            pos_ = 0;
            ++pass_;
        }
        const std::int64_t stampNs = st[pos_].monoNs + pass_ * rec_->spanNs;
        const int other = 1 - k_;
        if (rec_->opt.maxPace) {
            // The recording's time order across both cameras, as `hotgauge measure` feeds them.
            std::unique_lock<std::mutex> lock(rec_->mutex);
            rec_->nextNs[k_] = stampNs;
            rec_->cv.notify_all();
            if (!rec_->cv.wait_for(lock, std::chrono::milliseconds(timeoutMs),
                                   [&] { return stampNs <= rec_->nextNs[other]; }))
                return GrabStatus::Timeout;
        } else {
            // Behind the recording's clock (decoding is slower than its frame rate): skip to the
            // frame that is due now, as a camera's driver drops what nobody takes in time.
            while (pos_ + 1 < st.size() &&
                   rec_->epochNs + (st[pos_ + 1].monoNs + pass_ * rec_->spanNs - rec_->firstNs) <=
                       monoNowNs()) {
                ++pos_;
                ++counters_.droppedFrames;
            }
            const std::int64_t stampNs2 = st[pos_].monoNs + pass_ * rec_->spanNs;
            const std::int64_t dueNs = rec_->epochNs + (stampNs2 - rec_->firstNs);
            const std::int64_t waitNs = dueNs - monoNowNs();
            if (waitNs > timeoutMs * 1'000'000LL) {
                std::this_thread::sleep_for(std::chrono::milliseconds(timeoutMs));
                return GrabStatus::Timeout;
            }
            if (waitNs > 0) std::this_thread::sleep_for(std::chrono::nanoseconds(waitNs));
        }
        const size_t i = pos_++;
        publishNext();
        // Sequence numbers go on across passes, as a camera's would.
        info.sequence = st[i].index + pass_ * static_cast<std::int64_t>(st.back().index + 1);
        info.monoNs = rec_->opt.maxPace
                          ? stampNs
                          : rec_->epochNs + (st[i].monoNs + pass_ * rec_->spanNs - rec_->firstNs);
        const cv::Mat* frame = nullptr;
        if (rec_->opt.preload) {
            frame = &rec_->preloaded[k_][i];
        } else {
            if (std::string err = readers_[0]->readFrame(side_, i, raw_); !err.empty()) {
                detail = err;
                ++counters_.errorFrames;
                return GrabStatus::Skipped;
            }
            if (raw_.channels() != 1)
                toGrey(raw_, grey_), frame = &grey_;
            else
                frame = &raw_;
        }
        if (frame->size() != out.size() || frame->type() != out.type()) {
            const std::string where = rec_->opt.preload ? rec_->opt.dir + ": " + sideName(side_) + " frame " +
                                                              std::to_string(st[i].index)
                                                        : readers_[0]->framePath(side_, i);
            detail = where + ": the image is " + std::to_string(frame->cols) + "x" +
                     std::to_string(frame->rows) + (frame->depth() == CV_16U ? " 16-bit" : " 8-bit") +
                     ", unlike the recording's first " + std::to_string(out.cols) + "x" +
                     std::to_string(out.rows) + (out.depth() == CV_16U ? " 16-bit" : " 8-bit") + " frame";
            ++counters_.errorFrames;
            return GrabStatus::Skipped;
        }
        frame->copyTo(out);
        ++counters_.frames;
        return GrabStatus::Frame;
    }

  private:
    void publishNext() {
        if (!rec_->opt.maxPace) return;
        const std::vector<FrameStamp>& st = rec_->stamps[k_];
        std::int64_t next = kNever;
        if (pos_ < st.size())
            next = st[pos_].monoNs + pass_ * rec_->spanNs;
        else if (rec_->opt.loop && !st.empty())
            next = st[0].monoNs + (pass_ + 1) * rec_->spanNs;
        std::lock_guard<std::mutex> lock(rec_->mutex);
        rec_->nextNs[k_] = next;
        rec_->cv.notify_all();
    }

    std::shared_ptr<ReplayRecording> rec_;
    Side side_;
    int k_;
    bool open_ = false;
    size_t pos_ = 0;
    std::int64_t pass_ = 0;
    std::vector<std::unique_ptr<RecordingReader>> readers_;
    cv::Mat raw_, grey_;
    FrameSourceCounters counters_;
};

}  // namespace

std::string openReplay(const ReplayOptions& options, FrameSourcePtr& left, FrameSourcePtr& right) {
    auto rec = std::make_shared<ReplayRecording>();
    rec->opt = options;
    RecordingReader reader;
    if (std::string err = reader.open(options.dir); !err.empty()) return err;
    rec->firstNs = kNever;
    std::int64_t lastNs = std::numeric_limits<std::int64_t>::min();
    for (Side side : {Side::Left, Side::Right}) {
        const int k = sideIndex(side);
        rec->stamps[k] = reader.stamps(side);
        if (rec->stamps[k].empty())
            return options.dir + ": the " + std::string(sideName(side)) + " camera has no frames";
        rec->firstNs = std::min(rec->firstNs, rec->stamps[k].front().monoNs);
        lastNs = std::max(lastNs, rec->stamps[k].back().monoNs);
        cv::Mat first;
        if (std::string err = reader.readFrame(side, 0, first); !err.empty()) return err;
        if (first.channels() != 1) {
            cv::Mat g;
            toGrey(first, g);
            first = g;
        }
        if (first.depth() != CV_8U && first.depth() != CV_16U)
            return options.dir + ": " + sideName(side) + " frames are neither 8- nor 16-bit";
        const std::vector<FrameStamp>& st = rec->stamps[k];
        const double fps = st.size() > 1 ? 1e9 * static_cast<double>(st.size() - 1) /
                                               static_cast<double>(st.back().monoNs - st.front().monoNs)
                                         : 30.0;
        rec->format[k] = FrameFormat{first.size(), first.type(), fps, !options.maxPace};
        if (options.preload) {
            rec->preloaded[k].resize(st.size());
            for (size_t i = 0; i < st.size(); ++i) {
                cv::Mat f;
                if (std::string err = reader.readFrame(side, i, f); !err.empty()) return err;
                if (f.channels() != 1)
                    toGrey(f, rec->preloaded[k][i]);
                else
                    rec->preloaded[k][i] = f;
            }
        }
    }
    // A side not opened yet holds the other back at max pace (kNever would let it run ahead).
    for (int k = 0; k < 2; ++k) rec->nextNs[k] = rec->stamps[k].front().monoNs;
    const double fps = rec->format[0].nominalFps > 0 ? rec->format[0].nominalFps : 30.0;
    rec->spanNs = lastNs - rec->firstNs + static_cast<std::int64_t>(1e9 / fps);
    left = std::make_unique<ReplaySource>(rec, Side::Left);
    right = std::make_unique<ReplaySource>(rec, Side::Right);
    return {};
}

}  // namespace hotgauge::io
