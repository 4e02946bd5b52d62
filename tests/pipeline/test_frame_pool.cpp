// The capture stage's preallocated frame buffers.
#include <gtest/gtest.h>
#include <sys/mman.h>
#include <unistd.h>

#include <set>
#include <vector>

#include "pipeline/frame_pool.h"

namespace hotgauge::pipeline {
namespace {

io::FrameFormat frameFormat(int w, int h) {
    io::FrameFormat f;
    f.size = {w, h};
    f.type = CV_8UC1;
    return f;
}

// Pages of [data, data + bytes) the kernel has resident (mincore).
size_t residentPages(const unsigned char* data, size_t bytes) {
    const auto page = static_cast<uintptr_t>(::sysconf(_SC_PAGESIZE));
    const uintptr_t begin = reinterpret_cast<uintptr_t>(data) / page * page;
    const uintptr_t end = reinterpret_cast<uintptr_t>(data) + bytes;
    std::vector<unsigned char> vec((end - begin + page - 1) / page);
    EXPECT_EQ(::mincore(reinterpret_cast<void*>(begin), end - begin, vec.data()), 0);
    size_t n = 0;
    for (unsigned char v : vec) n += v & 1;
    return n;
}

TEST(FramePool, EverySlotIsResidentFromTheStart) {
    // A slot only allocated would become resident when first used — for the highest slots, when
    // a stall first fills the rings, days later: resident memory would step up then.
    FramePool pool(frameFormat(2704, 1520), 12);
    const auto page = static_cast<size_t>(::sysconf(_SC_PAGESIZE));
    for (int i = 0; i < pool.count(); ++i) {
        const cv::Mat& m = pool.slot(i).image;
        const size_t bytes = m.total() * m.elemSize();
        EXPECT_GE(residentPages(m.data, bytes), bytes / page) << "slot " << i;
    }
}

TEST(FramePool, HandsOutEachSlotOnceUntilReleased) {
    FramePool pool(frameFormat(64, 48), 5);
    std::set<int> held;
    for (int i = 0; i < 5; ++i) {
        const std::optional<int> s = pool.acquire();
        ASSERT_TRUE(s);
        EXPECT_TRUE(held.insert(*s).second) << "slot " << *s << " handed out twice";
    }
    EXPECT_FALSE(pool.acquire());
    EXPECT_EQ(pool.available(), 0);
    pool.release(3);
    EXPECT_EQ(pool.available(), 1);
    EXPECT_EQ(pool.acquire(), std::optional<int>(3));
}

// A slot released twice would be handed to two stages at once (one overwriting the other's frame):
// the process stops, naming it, in every build type.
TEST(FramePool, ASlotReleasedTwiceStopsTheProgram) {
    GTEST_FLAG_SET(death_test_style, "threadsafe");
    FramePool pool(frameFormat(64, 48), 2);
    const std::optional<int> s = pool.acquire();
    ASSERT_TRUE(s);
    pool.release(*s);
    EXPECT_DEATH(pool.release(*s), "internal error .*a frame slot released twice");
}

}  // namespace
}  // namespace hotgauge::pipeline
