// Bounded single-producer/single-consumer ring for stage hand-off: lock-free push and pop, a
// producer-side "drop the oldest" for stages that must never block, and a timed blocking wait on
// the consumer side (never a busy spin on a shared 2-core machine).
//
// Thread-safety: exactly one producer thread calls tryPush/pushEvictOldest, exactly one consumer
// thread calls tryPop/popWait; size() and notify() from anywhere. Capacity is fixed at
// construction. Elements are small trivially copyable handles (indices of preallocated frame
// buffers), stored in atomics: the producer may take back the oldest element while the consumer
// is reading it, and exactly one of the two wins it.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <type_traits>

namespace hotgauge::pipeline {

// 64 bytes on the x86-64 and ARM64 machines this runs on; the standard constant is not
// available in GCC 12 without a warning about ABI stability.
inline constexpr std::size_t kCacheLine = 64;

// Where a consumer sleeps. A ring has its own; a stage with two input rings (the pair stage) gives
// both the same one and sleeps until either has something.
class Waker {
  public:
    // Sleeps until ready() or the timeout; ready() is checked after announcing the wait, so a
    // notify() between the caller's last look and the sleep is not missed.
    template <class Ready>
    void wait(std::chrono::milliseconds timeout, Ready ready) {
        std::unique_lock<std::mutex> lock(mutex_);
        waiting_.store(true, std::memory_order_relaxed);
        std::atomic_thread_fence(std::memory_order_seq_cst);  // the other half of the pair above
        if (!ready()) cv_.wait_for(lock, timeout, ready);
        waiting_.store(false, std::memory_order_relaxed);
    }
    // The mutex is only touched when the consumer sleeps, so the producers' fast path stays
    // lock-free.
    void notifyIfWaiting() {
        // Orders the producer's element store before this load (a store-load pair, which x86
        // reorders without a fence): otherwise both sides could miss each other and the consumer
        // would sleep to its timeout with an element waiting.
        std::atomic_thread_fence(std::memory_order_seq_cst);
        if (waiting_.load(std::memory_order_relaxed)) notify();
    }
    void notify() {
        std::lock_guard<std::mutex> lock(mutex_);
        cv_.notify_all();
    }

  private:
    std::mutex mutex_;
    std::condition_variable cv_;
    std::atomic<bool> waiting_{false};
};

template <typename T>
class SpscRing {
    static_assert(std::is_trivially_copyable_v<T>, "rings carry handles, not frames");

  public:
    explicit SpscRing(std::size_t capacity) : capacity_(capacity), slots_(new std::atomic<T>[capacity]) {}
    SpscRing(const SpscRing&) = delete;
    SpscRing& operator=(const SpscRing&) = delete;

    [[nodiscard]] std::size_t capacity() const { return capacity_; }

    // Producer: false (nothing stored) when the ring is full.
    [[nodiscard]] bool tryPush(T value) {
        const std::uint64_t head = head_.load(std::memory_order_relaxed);
        if (head - tail_.load(std::memory_order_acquire) >= capacity_) return false;
        store(head, value);
        return true;
    }

    // Producer: stores `value` whatever happens; when the ring was full the oldest element is
    // taken out first and returned, so the caller can recycle what it refers to.
    [[nodiscard]] std::optional<T> pushEvictOldest(T value) {
        const std::uint64_t head = head_.load(std::memory_order_relaxed);
        std::optional<T> evicted;
        std::uint64_t tail = tail_.load(std::memory_order_acquire);
        if (head - tail >= capacity_) {
            const T oldest = slots_[tail % capacity_].load(std::memory_order_relaxed);
            // Fails only when the consumer took that element meanwhile: then there is room.
            if (tail_.compare_exchange_strong(tail, tail + 1, std::memory_order_acq_rel)) evicted = oldest;
        }
        store(head, value);
        return evicted;
    }

    // Consumer: the oldest element, if any.
    [[nodiscard]] std::optional<T> tryPop() {
        std::uint64_t tail = tail_.load(std::memory_order_acquire);
        for (;;) {
            if (tail == head_.load(std::memory_order_acquire)) return std::nullopt;
            const T v = slots_[tail % capacity_].load(std::memory_order_relaxed);
            // Counters never wrap (64 bits), so a successful exchange means `v` was still ours;
            // a failed one reloads `tail` (the producer evicted that element) and tries again.
            if (tail_.compare_exchange_weak(tail, tail + 1, std::memory_order_acq_rel)) return v;
        }
    }

    // Consumer: waits up to `timeout` for an element (so the caller sees its stop flag in time).
    [[nodiscard]] std::optional<T> popWait(std::chrono::milliseconds timeout) {
        if (auto v = tryPop()) return v;
        waker_->wait(timeout, [this] { return !empty(); });
        return tryPop();
    }

    // Before any push or pop: wake `waker` instead of the ring's own on every push.
    void shareWaker(Waker& waker) { waker_ = &waker; }

    // Either side: a snapshot (exact only when the other side is idle).
    [[nodiscard]] std::size_t size() const {
        const std::uint64_t t = tail_.load(std::memory_order_acquire);
        const std::uint64_t h = head_.load(std::memory_order_acquire);
        return h > t ? static_cast<std::size_t>(h - t) : 0;
    }
    [[nodiscard]] bool empty() const { return size() == 0; }

    // Wakes a waiting consumer (e.g. at shutdown).
    void notify() { waker_->notify(); }

  private:
    void store(std::uint64_t head, T value) {
        slots_[head % capacity_].store(value, std::memory_order_relaxed);
        head_.store(head + 1, std::memory_order_release);
        waker_->notifyIfWaiting();
    }

    const std::size_t capacity_;
    std::unique_ptr<std::atomic<T>[]> slots_;
    // Monotonic counters (index = counter % capacity): written by the producer ...
    alignas(kCacheLine) std::atomic<std::uint64_t> head_{0};
    // ... and by the consumer, or by the producer evicting the oldest.
    alignas(kCacheLine) std::atomic<std::uint64_t> tail_{0};
    alignas(kCacheLine) Waker ownWaker_;
    Waker* waker_ = &ownWaker_;
};

}  // namespace hotgauge::pipeline
