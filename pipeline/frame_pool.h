// Preallocated frame buffers of one camera and the lock-free free list that hands them out:
// rings carry slot numbers, never images, and nothing is allocated per frame.
//
// Thread-safety: acquire() and release() from any thread (one atomic bit mask); a slot's image
// and metadata belong to whoever acquired it until it is released.
#pragma once

#include <atomic>
#include <bit>
#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "core/check.h"
#include "io/frame_source.h"

namespace hotgauge::pipeline {

struct FrameSlot {
    cv::Mat image;                    // the source's format, allocated once
    io::FrameInfo info;               // from the source
    std::int64_t receivedMonoNs = 0;  // when the capture stage got it (CLOCK_MONOTONIC)
};

class FramePool {
  public:
    static constexpr int kMaxSlots = 64;

    FramePool(const io::FrameFormat& format, int count) : slots_(static_cast<size_t>(count)) {
        HG_ASSERT(count > 0 && count <= kMaxSlots, "a frame pool of 1 to 64 slots");
        // Every slot written once now: a buffer only allocated is not resident until first
        // touched, and acquire() hands out the lowest free slot, so the highest slots are first
        // used minutes or days later, when a stall fills the rings — resident memory would then
        // step up by a frame per camera (bench_pipeline saw +7.8 MiB steps at 2704x1520).
        for (FrameSlot& s : slots_)
            s.image.create(format.size, format.type), s.image.setTo(cv::Scalar::all(0));
        free_.store(count == kMaxSlots ? ~std::uint64_t{0} : (std::uint64_t{1} << count) - 1);
    }
    FramePool(const FramePool&) = delete;
    FramePool& operator=(const FramePool&) = delete;

    [[nodiscard]] std::optional<int> acquire() {
        std::uint64_t m = free_.load(std::memory_order_acquire);
        while (m) {
            const int i = std::countr_zero(m);
            if (free_.compare_exchange_weak(m, m & ~(std::uint64_t{1} << i), std::memory_order_acq_rel))
                return i;
        }
        return std::nullopt;
    }
    void release(int slot) {
        const std::uint64_t bit = std::uint64_t{1} << slot;
        const std::uint64_t before = free_.fetch_or(bit, std::memory_order_acq_rel);
        HG_ASSERT(!(before & bit), "a frame slot released twice: a bug in the stage hand-off");
    }

    [[nodiscard]] FrameSlot& slot(int i) { return slots_[static_cast<size_t>(i)]; }
    [[nodiscard]] int count() const { return static_cast<int>(slots_.size()); }
    [[nodiscard]] int available() const { return std::popcount(free_.load(std::memory_order_relaxed)); }

  private:
    std::vector<FrameSlot> slots_;
    std::atomic<std::uint64_t> free_{0};
};

}  // namespace hotgauge::pipeline
