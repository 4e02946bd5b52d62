// Pairing the two cameras' frames by timestamp: each left frame with the nearest right frame
// within a tolerance, each frame used at most once. Streaming, so the daemon and the offline
// tool pair the same way; bounded look-ahead (one frame per camera).
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

namespace hotgauge::measure {

struct StampRef {
    std::int64_t monoNs = 0;
    std::int64_t index = 0;     // the camera's frame index
    std::int64_t position = 0;  // caller's handle (position in a recording, buffer slot, ...)
};

struct FramePair {
    StampRef left, right;
    [[nodiscard]] std::int64_t skewNs() const { return right.monoNs - left.monoNs; }
};

class Pairer {
  public:
    // minIntervalNs: the least time between two frames of one camera (0 = no assumption). With
    // it a pair is certain as soon as no later frame could be nearer, instead of when the next
    // frame arrives: a live pipeline saves most of a frame period of latency (a left frame 4 ms
    // before its right one waited 33 ms at 30 fps for the next left frame to rule it out).
    explicit Pairer(std::int64_t toleranceNs, std::int64_t minIntervalNs = 0)
        : toleranceNs_(toleranceNs), minIntervalNs_(minIntervalNs) {}

    // Frames of one camera must come in increasing time.
    void pushLeft(const StampRef& s) { left_.push_back(s); }
    void pushRight(const StampRef& s) { right_.push_back(s); }
    // The next pair that is certain given the frames seen so far; with `flush` (end of input, or
    // a camera known to be silent) frames that wait for a look-ahead are decided now.
    [[nodiscard]] std::optional<FramePair> next(bool flush = false);

    // No more frames will come from this camera (0 left, 1 right; a recording's end): a pair
    // waiting for its look-ahead is decided, and once its frames are used up the other camera's
    // are unpaired at once instead of waiting for a partner that cannot come.
    void markEnded(int side) { ended_[side] = true; }

    // Bounded waiting: drops (as unpaired) every frame that is more than maxWaitNs older than the
    // newest frame of its own camera, so a camera that has gone slow or silent cannot make the
    // other one's frames pile up. Call it after next() has taken every pair it can: a frame whose
    // partner is already here is paired, not expired, however many frames came at once.
    void expire(std::int64_t maxWaitNs);
    // Called with (camera 0 left / 1 right, frame) for every frame dropped unpaired, so a caller
    // holding buffers for them can release them. Set it before pushing frames.
    void onUnpaired(std::function<void(int, const StampRef&)> handler) { onUnpaired_ = std::move(handler); }

    [[nodiscard]] std::int64_t unpairedLeft() const { return unpaired_[0]; }
    [[nodiscard]] std::int64_t unpairedRight() const { return unpaired_[1]; }
    [[nodiscard]] size_t pendingLeft() const { return left_.size(); }
    [[nodiscard]] size_t pendingRight() const { return right_.size(); }

  private:
    // A FIFO of one camera's stamps in one buffer reused from frame to frame (a std::deque
    // allocates a block every few dozen frames as its front and back move on: 0.1 allocations per
    // pair in the daemon's pair stage). It grows, by doubling, only past the most it ever held.
    class StampQueue {
      public:
        void push_back(const StampRef& s) {
            if (size_ == buf_.size()) grow();
            buf_[(head_ + size_) & (buf_.size() - 1)] = s;
            ++size_;
        }
        void pop_front() {
            head_ = (head_ + 1) & (buf_.size() - 1);
            --size_;
        }
        [[nodiscard]] const StampRef& operator[](size_t i) const {
            return buf_[(head_ + i) & (buf_.size() - 1)];
        }
        [[nodiscard]] const StampRef& front() const { return (*this)[0]; }
        [[nodiscard]] const StampRef& back() const { return (*this)[size_ - 1]; }
        [[nodiscard]] size_t size() const { return size_; }
        [[nodiscard]] bool empty() const { return size_ == 0; }

      private:
        void grow() {
            std::vector<StampRef> bigger(buf_.empty() ? 16 : 2 * buf_.size());  // a power of two
            for (size_t i = 0; i < size_; ++i) bigger[i] = (*this)[i];
            buf_.swap(bigger);
            head_ = 0;
        }
        std::vector<StampRef> buf_;
        size_t head_ = 0, size_ = 0;
    };

    void drop(int side);

    std::int64_t toleranceNs_;
    std::int64_t minIntervalNs_;
    StampQueue left_, right_;
    std::function<void(int, const StampRef&)> onUnpaired_;
    std::int64_t unpaired_[2] = {0, 0};
    bool ended_[2] = {false, false};
};

// Pairs two complete stamp lists (offline); unpaired counts in the pairer's counters.
[[nodiscard]] std::vector<FramePair> pairAll(const std::vector<StampRef>& left,
                                             const std::vector<StampRef>& right, std::int64_t toleranceNs,
                                             std::int64_t* unpairedLeft = nullptr,
                                             std::int64_t* unpairedRight = nullptr);

// Half the median frame interval of a stamp list (the default tolerance); 0 if fewer than 2.
[[nodiscard]] std::int64_t halfMedianIntervalNs(const std::vector<StampRef>& stamps);

}  // namespace hotgauge::measure
