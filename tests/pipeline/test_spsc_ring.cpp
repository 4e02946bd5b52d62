// SPSC ring: order, capacity, drop-oldest, timed waits, and two-thread stress runs (also under TSan).
#include <gtest/gtest.h>

#include <atomic>
#include <thread>
#include <vector>

#include "pipeline/spsc_ring.h"

namespace hotgauge::pipeline {
namespace {

TEST(SpscRing, KeepsOrderAndRefusesWhenFull) {
    SpscRing<int> r(3);
    EXPECT_EQ(r.capacity(), 3u);
    EXPECT_TRUE(r.tryPush(1));
    EXPECT_TRUE(r.tryPush(2));
    EXPECT_TRUE(r.tryPush(3));
    EXPECT_FALSE(r.tryPush(4));
    EXPECT_EQ(r.size(), 3u);
    EXPECT_EQ(r.tryPop().value(), 1);
    EXPECT_TRUE(r.tryPush(4));
    EXPECT_EQ(r.tryPop().value(), 2);
    EXPECT_EQ(r.tryPop().value(), 3);
    EXPECT_EQ(r.tryPop().value(), 4);
    EXPECT_FALSE(r.tryPop().has_value());
    EXPECT_TRUE(r.empty());
}

TEST(SpscRing, PopWaitTimesOutOnAnEmptyRingAndWakesOnPush) {
    SpscRing<int> r(4);
    const auto t0 = std::chrono::steady_clock::now();
    EXPECT_FALSE(r.popWait(std::chrono::milliseconds(20)).has_value());
    EXPECT_GE(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(15));
    std::thread producer([&] {
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
        EXPECT_TRUE(r.tryPush(42));
    });
    // Generous timeout: the point is that the value arrives, not how fast.
    const auto v = r.popWait(std::chrono::seconds(10));
    producer.join();
    ASSERT_TRUE(v.has_value());
    EXPECT_EQ(*v, 42);
}

TEST(SpscRing, TwoThreadsPassEveryValueOnceInOrder) {
    SpscRing<std::uint64_t> r(8);
    constexpr std::uint64_t kCount = 200000;
    std::uint64_t refused = 0;
    std::thread producer([&] {
        for (std::uint64_t i = 0; i < kCount;) {
            if (r.tryPush(i))
                ++i;
            else
                ++refused, std::this_thread::yield();
        }
    });
    std::uint64_t expect = 0, sum = 0;
    while (expect < kCount) {
        const auto v = r.popWait(std::chrono::milliseconds(100));
        if (!v) continue;
        ASSERT_EQ(*v, expect);
        sum += *v;
        ++expect;
    }
    producer.join();
    EXPECT_EQ(sum, kCount * (kCount - 1) / 2);
    EXPECT_TRUE(r.empty());
}

TEST(SpscRing, PushEvictOldestGivesBackTheOldestWhenFull) {
    SpscRing<int> r(2);
    EXPECT_FALSE(r.pushEvictOldest(1).has_value());
    EXPECT_FALSE(r.pushEvictOldest(2).has_value());
    const auto e = r.pushEvictOldest(3);
    ASSERT_TRUE(e.has_value());
    EXPECT_EQ(*e, 1);
    EXPECT_EQ(r.size(), 2u);
    EXPECT_EQ(r.tryPop().value(), 2);
    EXPECT_EQ(r.tryPop().value(), 3);
    EXPECT_FALSE(r.tryPop().has_value());
}

// The capture stage's use: the producer never waits; every value is either consumed or handed
// back evicted, exactly once, and what is consumed stays in order.
TEST(SpscRing, EvictingProducerAndConsumerAccountForEveryValueOnce) {
    SpscRing<std::uint64_t> r(4);
    constexpr std::uint64_t kCount = 200000;
    std::vector<std::uint8_t> seen(kCount, 0);
    std::uint64_t evictedCount = 0;
    std::atomic<bool> done{false};
    std::thread producer([&] {
        for (std::uint64_t i = 0; i < kCount; ++i)
            if (const auto e = r.pushEvictOldest(i)) ++seen[*e], ++evictedCount;
        done.store(true);
    });
    std::uint64_t consumed = 0, last = 0;
    std::vector<std::uint64_t> got;
    got.reserve(kCount);
    for (;;) {
        const auto v = r.popWait(std::chrono::milliseconds(50));
        if (v) {
            if (consumed) {
                ASSERT_GT(*v, last);
            }
            last = *v;
            got.push_back(*v);
            ++consumed;
            continue;
        }
        if (done.load() && r.empty()) break;
    }
    producer.join();
    for (std::uint64_t v : got) ++seen[v];
    EXPECT_EQ(consumed + evictedCount, kCount);
    for (std::uint64_t i = 0; i < kCount; ++i) ASSERT_EQ(seen[i], 1) << "value " << i;
}

}  // namespace
}  // namespace hotgauge::pipeline
