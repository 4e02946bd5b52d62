// Bounded single-producer/single-consumer ring for stage hand-off: lock-free push and pop,
// a timed blocking wait on the consumer side (never a busy spin on a shared 2-core machine).
//
// Thread-safety: exactly one producer thread calls tryPush/pushOverwrite, exactly one consumer
// thread calls tryPop/popWait. Capacity is fixed at construction; elements are moved, so rings
// carry small handles (indices of preallocated frame buffers), not frames.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <mutex>
#include <new>
#include <optional>
#include <vector>

namespace hotgauge::pipeline {

// 64 bytes on the x86-64 and ARM64 machines this runs on; the standard constant is not
// available in GCC 12 without a warning about ABI stability.
inline constexpr std::size_t kCacheLine = 64;

template <typename T>
class SpscRing {
public:
    explicit SpscRing(std::size_t capacity) : slots_(capacity + 1) {}
    SpscRing(const SpscRing&) = delete;
    SpscRing& operator=(const SpscRing&) = delete;

    [[nodiscard]] std::size_t capacity() const { return slots_.size() - 1; }

    // Producer: false (and `value` untouched) when the ring is full.
    [[nodiscard]] bool tryPush(T&& value) {
        const std::size_t head = head_.load(std::memory_order_relaxed);
        const std::size_t next = advance(head);
        if (next == tailCache_) {
            tailCache_ = tail_.load(std::memory_order_acquire);
            if (next == tailCache_) return false;
        }
        slots_[head] = std::move(value);
        head_.store(next, std::memory_order_release);
        wakeConsumer();
        return true;
    }

    // Consumer: the oldest element, if any.
    [[nodiscard]] std::optional<T> tryPop() {
        const std::size_t tail = tail_.load(std::memory_order_relaxed);
        if (tail == headCache_) {
            headCache_ = head_.load(std::memory_order_acquire);
            if (tail == headCache_) return std::nullopt;
        }
        std::optional<T> out(std::move(slots_[tail]));
        tail_.store(advance(tail), std::memory_order_release);
        return out;
    }

    // Consumer: waits up to `timeout` for an element (so the caller sees its stop flag in time).
    [[nodiscard]] std::optional<T> popWait(std::chrono::milliseconds timeout) {
        if (auto v = tryPop()) return v;
        std::unique_lock<std::mutex> lock(mutex_);
        waiting_.store(true, std::memory_order_seq_cst);
        // Re-check after announcing the wait: a push between tryPop and here must not be missed.
        if (auto v = tryPop()) {
            waiting_.store(false, std::memory_order_relaxed);
            return v;
        }
        cv_.wait_for(lock, timeout, [this] { return !empty(); });
        waiting_.store(false, std::memory_order_relaxed);
        return tryPop();
    }

    // Either side: a snapshot (exact only when the other side is idle).
    [[nodiscard]] std::size_t size() const {
        const std::size_t h = head_.load(std::memory_order_acquire), t = tail_.load(std::memory_order_acquire);
        return h >= t ? h - t : h + slots_.size() - t;
    }
    [[nodiscard]] bool empty() const { return size() == 0; }

    // Wakes a waiting consumer (e.g. at shutdown).
    void notify() {
        std::lock_guard<std::mutex> lock(mutex_);
        cv_.notify_all();
    }

private:
    [[nodiscard]] std::size_t advance(std::size_t i) const { return i + 1 == slots_.size() ? 0 : i + 1; }

    void wakeConsumer() {
        // The mutex is only touched when the consumer sleeps, so the fast path stays lock-free.
        if (waiting_.load(std::memory_order_seq_cst)) {
            std::lock_guard<std::mutex> lock(mutex_);
            cv_.notify_one();
        }
    }

    std::vector<T> slots_;
    alignas(kCacheLine) std::atomic<std::size_t> head_{0};  // written by the producer
    alignas(kCacheLine) std::size_t tailCache_ = 0;         // producer's view of tail_
    alignas(kCacheLine) std::atomic<std::size_t> tail_{0};  // written by the consumer
    alignas(kCacheLine) std::size_t headCache_ = 0;         // consumer's view of head_
    alignas(kCacheLine) std::atomic<bool> waiting_{false};
    std::mutex mutex_;
    std::condition_variable cv_;
};

}  // namespace hotgauge::pipeline
