// SPSC ring: order, capacity, timed waits, and a two-thread stress run (also under TSan).
#include <gtest/gtest.h>

#include <thread>

#include "pipeline/spsc_ring.h"

namespace hotgauge::pipeline {
namespace {

TEST(SpscRing, KeepsOrderAndRefusesWhenFull) {
    SpscRing<int> r(3);
    EXPECT_EQ(r.capacity(), 3u);
    EXPECT_TRUE(r.tryPush(1));
    EXPECT_TRUE(r.tryPush(2));
    EXPECT_TRUE(r.tryPush(3));
    int four = 4;
    EXPECT_FALSE(r.tryPush(std::move(four)));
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
            std::uint64_t v = i;
            if (r.tryPush(std::move(v))) ++i;
            else ++refused, std::this_thread::yield();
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

}  // namespace
}  // namespace hotgauge::pipeline
