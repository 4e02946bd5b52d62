// V4l2Source against the fake V4L2 device (LD_PRELOAD shim): pixels, sequence, refusals, faults, leaks.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <linux/videodev2.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <fstream>
#include <iterator>
#include <opencv2/imgcodecs.hpp>
#include <thread>

#include "io/v4l2_source.h"
#include "tests/fakev4l2/fake_v4l2_pattern.h"
#include "tests/support/child_process.h"
#include "tests/support/files.h"
#include "tests/v4l2/fake_camera.h"

namespace hotgauge::io {
namespace {

using hotgauge::testing::FakeCamera;
using hotgauge::testing::LogCapture;
namespace fs = std::filesystem;

const std::string kDev = "/dev/hotgauge-fake0";
constexpr int kLong = 10'000;  // ms: generous, a loaded machine must not fail a test

std::int64_t monoNow() {
    timespec t{};
    clock_gettime(CLOCK_MONOTONIC, &t);
    return static_cast<std::int64_t>(t.tv_sec) * 1'000'000'000 + t.tv_nsec;
}

V4l2Settings settings(const std::string& fourcc, int w = 64, int h = 48) {
    V4l2Settings s;
    s.devicePath = kDev;
    s.side = Side::Left;
    s.widthPx = w;
    s.heightPx = h;
    s.pixelFormat = fourcc;
    return s;
}

cv::Mat allocate(const FrameSource& src) {
    const FrameFormat f = src.format();
    return cv::Mat(f.size, f.type, cv::Scalar(0));
}

// Mean absolute difference between a grabbed frame and the fake's pattern of `sequence`.
double patternError(const cv::Mat& m, std::uint32_t sequence) {
    double sum = 0;
    for (int y = 0; y < m.rows; ++y)
        for (int x = 0; x < m.cols; ++x) {
            const double want = m.depth() == CV_16U ? fakev4l2::pattern16(x, y, sequence)
                                                    : fakev4l2::pattern8(x, y, sequence);
            const double got = m.depth() == CV_16U ? m.at<std::uint16_t>(y, x) : m.at<std::uint8_t>(y, x);
            sum += std::abs(want - got);
        }
    return sum / (m.rows * m.cols);
}

struct Grabbed {
    GrabStatus status;
    FrameInfo info;
    std::string detail;
};

Grabbed grabOne(FrameSource& src, cv::Mat& out, int timeoutMs = kLong) {
    Grabbed g{};
    g.status = src.grab(out, g.info, timeoutMs, g.detail);
    return g;
}

class V4l2Fake : public ::testing::Test {
  protected:
    void SetUp() override {
        ASSERT_TRUE(hotgauge::testing::fakeV4l2Loaded()) << "the fake V4L2 shim is not loaded: run through "
                                                            "ctest or set LD_PRELOAD=" HOTGAUGE_FAKE_V4L2_LIB;
    }
    FakeCamera cam;
};

// ---- pixels, sequence, timestamps, per format ----

class V4l2Format : public V4l2Fake, public ::testing::WithParamInterface<const char*> {};

TEST_P(V4l2Format, DeliversThePatternOfEachSequenceNumber) {
    const std::string fourcc = GetParam();
    // Row padding: a converter that ignores bytesperline shears the image and fails the pattern.
    cam.configure(kDev + " 80x60 GREY 100 row_padding=24");
    V4l2Source src(settings(fourcc));
    const std::int64_t before = monoNow();
    ASSERT_EQ(src.open(), "");
    cv::Mat out = allocate(src);
    const uchar* data = out.data;
    std::int64_t lastNs = 0;
    for (std::uint32_t i = 0; i < 6; ++i) {
        const Grabbed g = grabOne(src, out);
        ASSERT_EQ(g.status, GrabStatus::Frame) << g.detail;
        EXPECT_EQ(g.info.sequence, i);
        EXPECT_EQ(out.data, data) << "the source reallocated the caller's frame";
        if (fourcc == "MJPG") {
            EXPECT_LT(patternError(out, i), 3.0) << "frame " << i;
            EXPECT_GT(patternError(out, i + 1), 15.0) << "frame " << i << " looks like the next one";
        } else {
            EXPECT_EQ(patternError(out, i), 0.0) << "frame " << i;
        }
        // Kernel timestamps on CLOCK_MONOTONIC: after the stream started, not in the future.
        EXPECT_GT(g.info.monoNs, before);
        EXPECT_LE(g.info.monoNs, monoNow());
        EXPECT_GT(g.info.monoNs, lastNs);
        lastNs = g.info.monoNs;
    }
    EXPECT_EQ(src.counters().frames, 6);
    EXPECT_EQ(src.counters().droppedFrames, 0);
    EXPECT_EQ(src.counters().errorFrames, 0);
    EXPECT_EQ(src.format().type, fourcc == "Y16" ? CV_16UC1 : CV_8UC1);
}

INSTANTIATE_TEST_SUITE_P(AllFormats, V4l2Format, ::testing::Values("GREY", "Y16", "YUYV", "MJPG"));

TEST_F(V4l2Fake, DecodesMjpegWithoutHuffmanTables) {
    // What UVC cameras send: the decoder must supply the standard tables itself.
    cam.configure(kDev + " 64x48 MJPG 100 jpeg_dht=0");
    V4l2Source src(settings("MJPG"));
    ASSERT_EQ(src.open(), "");
    cv::Mat out = allocate(src);
    for (std::uint32_t i = 0; i < 3; ++i) {
        const Grabbed g = grabOne(src, out);
        ASSERT_EQ(g.status, GrabStatus::Frame) << g.detail;
        EXPECT_LT(patternError(out, i), 3.0);
    }
}

TEST_F(V4l2Fake, ImagesFromAFolderArriveInOrderAndLoop) {
    const fs::path left = cam.dir() / "recording" / "left";
    fs::create_directories(left);
    std::vector<cv::Mat> frames;
    for (int i = 0; i < 3; ++i) {
        cv::Mat m(48, 64, CV_16UC1);
        cv::randu(m, 0, 65535);
        frames.push_back(m);
        char name[16];
        std::snprintf(name, sizeof name, "%06d.png", i);
        ASSERT_TRUE(cv::imwrite((left / name).string(), m));
    }
    cam.configure(kDev + " 64x48 Y16 100 images=" + left.string());
    V4l2Source src(settings("Y16"));
    ASSERT_EQ(src.open(), "");
    cv::Mat out = allocate(src);
    for (int i = 0; i < 5; ++i) {
        const Grabbed g = grabOne(src, out);
        ASSERT_EQ(g.status, GrabStatus::Frame) << g.detail;
        EXPECT_EQ(cv::norm(out, frames[i % 3], cv::NORM_INF), 0.0) << "frame " << i;
    }
}

// ---- what open() refuses ----

TEST_F(V4l2Fake, RefusesAnotherGrantedSizeNamingBoth) {
    cam.configure(kDev + " 64x48 GREY 30 grant_size=320x240");
    const int fds = hotgauge::testing::openFdCount();
    V4l2Source src(settings("GREY"));
    const std::string err = src.open();
    EXPECT_NE(err.find(kDev), std::string::npos) << err;
    EXPECT_NE(err.find("64x48 GREY"), std::string::npos) << err;
    EXPECT_NE(err.find("320x240 GREY"), std::string::npos) << err;
    EXPECT_FALSE(src.isOpen());
    EXPECT_EQ(hotgauge::testing::openFdCount(), fds);
}

TEST_F(V4l2Fake, RefusesAnotherGrantedPixelFormatNamingBoth) {
    cam.configure(kDev + " 64x48 GREY 30 formats=YUYV,MJPG");
    V4l2Source src(settings("GREY"));
    const std::string err = src.open();
    EXPECT_NE(err.find("asked for 64x48 GREY"), std::string::npos) << err;
    EXPECT_NE(err.find("granted 64x48 YUYV"), std::string::npos) << err;
}

TEST_F(V4l2Fake, RefusesTimestampsNotOnTheMonotonicClock) {
    for (const char* clock : {"unknown", "copy"}) {
        cam.configure(kDev + " 64x48 GREY 30 clock=" + clock);
        V4l2Source src(settings("GREY"));
        const std::string err = src.open();
        EXPECT_NE(err.find("not CLOCK_MONOTONIC"), std::string::npos) << clock << ": " << err;
        EXPECT_FALSE(src.isOpen());
    }
    cam.configure(kDev + " 64x48 GREY 30 clock=monotonic");
    V4l2Source ok(settings("GREY"));
    EXPECT_EQ(ok.open(), "");
}

TEST_F(V4l2Fake, RefusesADeviceWithoutStreaming) {
    cam.configure(kDev + " 64x48 GREY 30 streaming=0");
    V4l2Source src(settings("GREY"));
    EXPECT_NE(src.open().find("does not support streaming"), std::string::npos);
}

TEST_F(V4l2Fake, RefusesAMissingDeviceAndBadSettings) {
    cam.configure(kDev + " 64x48 GREY 30");
    V4l2Settings s = settings("GREY");
    s.devicePath = "/dev/hotgauge-no-such-camera";
    V4l2Source missing(s);
    const std::string err = missing.open();
    EXPECT_NE(err.find("/dev/hotgauge-no-such-camera[left]: cannot open"), std::string::npos) << err;
    EXPECT_NE(checkV4l2Settings(settings("RGB3")).find("'RGB3'"), std::string::npos);
    EXPECT_NE(checkV4l2Settings(settings("GREY", 0, 48)).find("size"), std::string::npos);
    V4l2Settings few = settings("GREY");
    few.bufferCount = 1;
    EXPECT_NE(checkV4l2Settings(few).find("buffer count"), std::string::npos);
    EXPECT_EQ(checkV4l2Settings(settings("MJPEG")), "");
}

TEST_F(V4l2Fake, SecondSourceOnTheSameCameraIsBusy) {
    cam.configure(kDev + " 64x48 GREY 30");
    V4l2Source a(settings("GREY")), b(settings("GREY"));
    ASSERT_EQ(a.open(), "");
    const std::string err = b.open();
    EXPECT_NE(err.find("Device or resource busy"), std::string::npos) << err;
    a.close();
    EXPECT_EQ(b.open(), "");
}

// ---- sequence numbers ----

TEST_F(V4l2Fake, CountsSequenceGapsExactly) {
    cam.configure(kDev + " 64x48 GREY 200 drop=3,7-9");
    V4l2Source src(settings("GREY"));
    ASSERT_EQ(src.open(), "");
    cv::Mat out = allocate(src);
    std::vector<std::int64_t> seen;
    while (seen.empty() || seen.back() < 12) {
        const Grabbed g = grabOne(src, out);
        ASSERT_EQ(g.status, GrabStatus::Frame) << g.detail;
        EXPECT_EQ(patternError(out, static_cast<std::uint32_t>(g.info.sequence)), 0.0);
        seen.push_back(g.info.sequence);
    }
    EXPECT_EQ(seen, (std::vector<std::int64_t>{0, 1, 2, 4, 5, 6, 10, 11, 12}));
    EXPECT_EQ(src.counters().droppedFrames, 4);
    EXPECT_EQ(src.counters().frames, 9);
}

TEST_F(V4l2Fake, SequenceWrapsAt32BitsWithoutFalseDrops) {
    // Raw sequence 4294967290 + n: frame 6 is raw 0 and is dropped right at the wrap, frame 9
    // (raw 3) after it.
    cam.configure(kDev + " 64x48 GREY 200 seq_start=4294967290 drop=6,9");
    V4l2Source src(settings("GREY"));
    ASSERT_EQ(src.open(), "");
    cv::Mat out = allocate(src);
    std::vector<std::int64_t> seen;
    for (int i = 0; i < 10; ++i) {
        const Grabbed g = grabOne(src, out);
        ASSERT_EQ(g.status, GrabStatus::Frame) << g.detail;
        EXPECT_EQ(patternError(out, static_cast<std::uint32_t>(g.info.sequence)), 0.0);
        seen.push_back(g.info.sequence);
    }
    const std::int64_t s0 = 4294967290LL;
    EXPECT_EQ(seen, (std::vector<std::int64_t>{s0, s0 + 1, s0 + 2, s0 + 3, s0 + 4, s0 + 5, s0 + 7, s0 + 8,
                                               s0 + 10, s0 + 11}));
    EXPECT_EQ(src.counters().droppedFrames, 2);
}

TEST_F(V4l2Fake, RunTimeDropsAreCounted) {
    cam.configure(kDev + " 64x48 GREY 200");
    V4l2Source src(settings("GREY"));
    ASSERT_EQ(src.open(), "");
    cv::Mat out = allocate(src);
    ASSERT_EQ(grabOne(src, out).status, GrabStatus::Frame);
    cam.command("drop " + kDev + " 5");
    std::int64_t last = 0;
    for (int i = 0; i < 4; ++i) {
        const Grabbed g = grabOne(src, out);
        ASSERT_EQ(g.status, GrabStatus::Frame) << g.detail;
        last = g.info.sequence;
    }
    EXPECT_EQ(src.counters().droppedFrames, 5);
    EXPECT_EQ(last, 4 + 5);
}

// ---- bad buffers ----

TEST_F(V4l2Fake, ErrorBuffersAreSkippedCountedAndTheStreamGoesOn) {
    LogCapture log;
    cam.configure(kDev + " 64x48 GREY 200 error=2,5-6");
    V4l2Source src(settings("GREY"));
    ASSERT_EQ(src.open(), "");
    cv::Mat out = allocate(src);
    std::vector<std::int64_t> frames, skipped;
    for (int i = 0; i < 10; ++i) {
        const Grabbed g = grabOne(src, out);
        ASSERT_TRUE(g.status == GrabStatus::Frame || g.status == GrabStatus::Skipped) << g.detail;
        (g.status == GrabStatus::Frame ? frames : skipped).push_back(g.info.sequence);
    }
    EXPECT_EQ(skipped, (std::vector<std::int64_t>{2, 5, 6}));
    EXPECT_EQ(frames, (std::vector<std::int64_t>{0, 1, 3, 4, 7, 8, 9}));
    EXPECT_EQ(src.counters().errorFrames, 3);
    EXPECT_EQ(src.v4l2Counters().errorBuffers, 3);
    EXPECT_EQ(src.counters().droppedFrames, 0);  // flagged frames are not missing frames
    EXPECT_EQ(log.count("flagged buffer"), 1) << "a problem is logged once, not per frame";
}

TEST_F(V4l2Fake, ShortBuffersAreSkipped) {
    cam.configure(kDev + " 64x48 YUYV 200 short=1");
    V4l2Source src(settings("YUYV"));
    ASSERT_EQ(src.open(), "");
    cv::Mat out = allocate(src);
    EXPECT_EQ(grabOne(src, out).status, GrabStatus::Frame);
    const Grabbed g = grabOne(src, out);
    EXPECT_EQ(g.status, GrabStatus::Skipped);
    EXPECT_NE(g.detail.find("short buffer"), std::string::npos) << g.detail;
    EXPECT_EQ(grabOne(src, out).status, GrabStatus::Frame);
    EXPECT_EQ(src.v4l2Counters().shortBuffers, 1);
}

TEST_F(V4l2Fake, BrokenJpegIsSkipped) {
    cam.configure(kDev + " 64x48 MJPG 200 corrupt=1 short=3");
    V4l2Source src(settings("MJPG"));
    ASSERT_EQ(src.open(), "");
    cv::Mat out = allocate(src);
    std::vector<GrabStatus> st;
    for (int i = 0; i < 5; ++i) st.push_back(grabOne(src, out).status);
    EXPECT_EQ(st, (std::vector<GrabStatus>{GrabStatus::Frame, GrabStatus::Skipped, GrabStatus::Frame,
                                           GrabStatus::Skipped, GrabStatus::Frame}));
    EXPECT_EQ(src.v4l2Counters().badJpeg, 2);
    EXPECT_LT(patternError(out, 4), 3.0);
}

TEST_F(V4l2Fake, JpegOfAnotherSizeIsSkippedWithoutReallocatingTheFrame) {
    cam.configure(kDev + " 64x48 MJPG 200 jpeg_size=32x24");
    V4l2Source src(settings("MJPG"));
    ASSERT_EQ(src.open(), "");
    cv::Mat out = allocate(src);
    const uchar* data = out.data;
    const Grabbed g = grabOne(src, out);
    EXPECT_EQ(g.status, GrabStatus::Skipped);
    EXPECT_NE(g.detail.find("is 32x24, expected 64x48"), std::string::npos) << g.detail;
    EXPECT_EQ(out.data, data);
    EXPECT_EQ(out.size(), cv::Size(64, 48));
}

TEST_F(V4l2Fake, ABufferNeverQueuedIsIgnoredAndCounted) {
    cam.configure(kDev + " 64x48 GREY 200 bogus=2");
    V4l2Source src(settings("GREY"));
    ASSERT_EQ(src.open(), "");
    cv::Mat out = allocate(src);
    std::vector<std::int64_t> frames;
    int skipped = 0;
    while (frames.size() < 5) {
        const Grabbed g = grabOne(src, out);
        if (g.status == GrabStatus::Skipped) {
            ++skipped;
            EXPECT_NE(g.detail.find("not queued"), std::string::npos) << g.detail;
            continue;
        }
        ASSERT_EQ(g.status, GrabStatus::Frame) << g.detail;
        frames.push_back(g.info.sequence);
    }
    EXPECT_EQ(skipped, 1);
    EXPECT_EQ(frames, (std::vector<std::int64_t>{0, 1, 2, 3, 4}));
    EXPECT_EQ(src.v4l2Counters().bogusBuffers, 1);
    EXPECT_EQ(src.counters().droppedFrames, 0);
}

// ---- unplug and stall ----

TEST_F(V4l2Fake, UnplugIsLostReopenFailsUntilReplug) {
    cam.configure(kDev + " 64x48 GREY 200");
    V4l2Source src(settings("GREY"));
    ASSERT_EQ(src.open(), "");
    cv::Mat out = allocate(src);
    ASSERT_EQ(grabOne(src, out).status, GrabStatus::Frame);
    cam.command("unplug " + kDev);
    Grabbed g = grabOne(src, out);
    // Frames already done before the unplug may still come; then the loss.
    for (int i = 0; i < 8 && g.status == GrabStatus::Frame; ++i) g = grabOne(src, out);
    ASSERT_EQ(g.status, GrabStatus::Lost);
    EXPECT_NE(g.detail.find("POLLHUP"), std::string::npos) << g.detail;
    EXPECT_EQ(grabOne(src, out).status, GrabStatus::Lost) << "stays lost until closed";
    src.close();
    const std::string err = src.open();
    EXPECT_NE(err.find("No such file"), std::string::npos) << err;
    EXPECT_FALSE(src.isOpen());
    cam.command("replug " + kDev);
    ASSERT_EQ(src.open(), "");
    g = grabOne(src, out);
    ASSERT_EQ(g.status, GrabStatus::Frame) << g.detail;
    EXPECT_EQ(g.info.sequence, 0) << "a new stream starts counting again";
    EXPECT_EQ(src.counters().opens, 2);
}

TEST_F(V4l2Fake, ScheduledUnplugAfterFiveFramesAndReplugByItself) {
    cam.configure(kDev + " 64x48 GREY 200 unplug_at=5 replug_after_ms=300 once=1");
    V4l2Source src(settings("GREY"));
    ASSERT_EQ(src.open(), "");
    cv::Mat out = allocate(src);
    int frames = 0;
    Grabbed g{};
    while ((g = grabOne(src, out)).status == GrabStatus::Frame) ++frames;
    EXPECT_EQ(g.status, GrabStatus::Lost);
    EXPECT_EQ(frames, 5);
    src.close();
    // It comes back on its own: retry as the daemon would (bounded, not timed).
    std::string err;
    for (int i = 0; i < 200; ++i) {
        if ((err = src.open()).empty()) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    ASSERT_EQ(err, "");
    for (int i = 0; i < 10; ++i)
        ASSERT_EQ(grabOne(src, out).status, GrabStatus::Frame) << "once=1: no second unplug";
}

TEST_F(V4l2Fake, StallGivesTimeoutThenTheStreamResumes) {
    cam.configure(kDev + " 64x48 GREY 100 stall_at=3 stall_ms=3000");
    V4l2Source src(settings("GREY"));
    ASSERT_EQ(src.open(), "");
    cv::Mat out = allocate(src);
    for (int i = 0; i < 3; ++i) ASSERT_EQ(grabOne(src, out).info.sequence, i);
    EXPECT_EQ(grabOne(src, out, 300).status, GrabStatus::Timeout);
    const Grabbed g = grabOne(src, out);
    ASSERT_EQ(g.status, GrabStatus::Frame) << g.detail;
    EXPECT_EQ(g.info.sequence, 3);
    EXPECT_EQ(src.counters().droppedFrames, 0);
}

TEST_F(V4l2Fake, RunTimeStallFromTheControlFile) {
    cam.configure(kDev + " 64x48 GREY 100");
    V4l2Source src(settings("GREY"));
    ASSERT_EQ(src.open(), "");
    cv::Mat out = allocate(src);
    ASSERT_EQ(grabOne(src, out).status, GrabStatus::Frame);
    cam.command("stall " + kDev + " 2000");
    // Buffers filled before the command may still be waiting; after them, nothing.
    Grabbed g = grabOne(src, out, 300);
    for (int i = 0; i < 8 && g.status == GrabStatus::Frame; ++i) g = grabOne(src, out, 300);
    EXPECT_EQ(g.status, GrabStatus::Timeout);
    EXPECT_EQ(grabOne(src, out).status, GrabStatus::Frame);
}

TEST_F(V4l2Fake, HundredUnplugReplugCyclesLeakNothing) {
    cam.configure(kDev + " 64x48 GREY 500");
    V4l2Source src(settings("GREY"));
    cv::Mat out = allocate(src);
    auto cycle = [&](bool check) {
        ASSERT_EQ(src.open(), "");
        if (check) {
            // The test can see a leak: the client's 4 mappings plus the shim's own one.
            EXPECT_EQ(hotgauge::testing::mapsLines("hotgauge-fake-v4l2"), 5);
        }
        ASSERT_EQ(grabOne(src, out).status, GrabStatus::Frame);
        cam.command("unplug " + kDev);
        Grabbed g{};
        for (int i = 0; i < 8 && (g = grabOne(src, out)).status == GrabStatus::Frame; ++i) {
        }
        ASSERT_EQ(g.status, GrabStatus::Lost);
        src.close();
        ASSERT_NE(src.open(), "");
        cam.command("replug " + kDev);
    };
    cycle(true);  // warm-up: loggers, OpenCV and the shim allocate their first things here
    const int fds = hotgauge::testing::openFdCount();
    const int maps = hotgauge::testing::mapsLines();
    for (int i = 0; i < 100; ++i) {
        cycle(i == 0);
        if (HasFatalFailure()) return;
    }
    EXPECT_EQ(hotgauge::testing::openFdCount(), fds);
    EXPECT_EQ(hotgauge::testing::mapsLines("hotgauge-fake-v4l2"), 0);
#if !defined(__SANITIZE_ADDRESS__)
    // The allocator may map a little more; a leak would be 100s of lines. (ASan's quarantine keeps
    // freed memory and maps ever more of it, so there the shim's lines above and LSan must do.)
    EXPECT_LT(hotgauge::testing::mapsLines() - maps, 10);
#else
    (void)maps;
#endif
    EXPECT_EQ(src.counters().opens, 101);
}

TEST_F(V4l2Fake, HundredOpenCloseCyclesLeakNothing) {
    cam.configure(kDev + " 64x48 MJPG 500");
    V4l2Source src(settings("MJPG"));
    cv::Mat out = allocate(src);
    ASSERT_EQ(src.open(), "");
    src.close();
    const int fds = hotgauge::testing::openFdCount();
    for (int i = 0; i < 100; ++i) {
        ASSERT_EQ(src.open(), "");
        ASSERT_EQ(grabOne(src, out).status, GrabStatus::Frame);
        src.close();
    }
    EXPECT_EQ(hotgauge::testing::openFdCount(), fds);
    EXPECT_EQ(hotgauge::testing::mapsLines("hotgauge-fake-v4l2"), 0);
}

// ---- controls and frame rate ----

struct Probe {
    int fd;
    explicit Probe(const std::string& path) : fd(::open(path.c_str(), O_RDWR | O_CLOEXEC)) {}
    ~Probe() {
        if (fd >= 0) ::close(fd);
    }
    int control(std::uint32_t id) const {
        v4l2_control c{};
        c.id = id;
        return ::ioctl(fd, VIDIOC_G_CTRL, &c) == 0 ? c.value : -12345;
    }
    double fps() const {
        v4l2_streamparm p{};
        p.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        if (::ioctl(fd, VIDIOC_G_PARM, &p) != 0) return -1;
        return static_cast<double>(p.parm.capture.timeperframe.denominator) /
               p.parm.capture.timeperframe.numerator;
    }
};

TEST_F(V4l2Fake, SetsExposureGainAndFrameRateWhenOffered) {
    LogCapture log;
    cam.configure(kDev + " 64x48 GREY 30");
    V4l2Settings s = settings("GREY");
    s.exposure100us = 250;
    s.gain = 10;
    s.frameRateHz = 25;
    V4l2Source src(s);
    {
        const Probe before(kDev);
        ASSERT_GE(before.fd, 0);
        EXPECT_EQ(before.control(V4L2_CID_EXPOSURE_ABSOLUTE), 156);
        EXPECT_NEAR(before.fps(), 30.0, 1e-9);
    }
    ASSERT_EQ(src.open(), "");
    const Probe p(kDev);  // a second open file sees the device's controls, as with V4L2
    EXPECT_EQ(p.control(V4L2_CID_EXPOSURE_AUTO), V4L2_EXPOSURE_MANUAL);
    EXPECT_EQ(p.control(V4L2_CID_EXPOSURE_ABSOLUTE), 250);
    EXPECT_EQ(p.control(V4L2_CID_AUTOGAIN), 0);
    EXPECT_EQ(p.control(V4L2_CID_GAIN), 10);
    EXPECT_NEAR(p.fps(), 25.0, 1e-9);
    EXPECT_EQ(src.format().nominalFps, 25.0);
    EXPECT_EQ(log.count("warn"), 0);
}

TEST_F(V4l2Fake, OutOfRangeControlIsClampedWithAWarning) {
    LogCapture log;
    cam.configure(kDev + " 64x48 GREY 30");
    V4l2Settings s = settings("GREY");
    s.gain = 1000;
    V4l2Source src(s);
    ASSERT_EQ(src.open(), "");
    EXPECT_EQ(Probe(kDev).control(V4L2_CID_GAIN), 255);
    EXPECT_EQ(log.count("outside the driver's 0..255"), 1);
}

// The camera's lines go through the project's logger (io/log.h): on stderr, and to the journal
// with their syslog priority, so `journalctl -p warning` finds a camera warning. In a child
// process: the journal decision is made once per process (ctest runs each case in its own).
TEST_F(V4l2Fake, LinesGoToTheJournalWithTheirPriority) {
    cam.configure(kDev + " 64x48 GREY 30");
    const std::string base = ::testing::TempDir() + "hotgauge_v4l2_log_" + std::to_string(::getpid());
    const int code = testsupport::inChild([&] {
        const int err = ::open((base + ".err").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        const int out = ::open((base + ".out").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (err < 0 || out < 0 || ::dup2(err, 2) < 0 || ::dup2(out, 1) < 0) return 3;
        struct stat st {};
        ::fstat(2, &st);
        ::setenv("JOURNAL_STREAM", (std::to_string(st.st_dev) + ":" + std::to_string(st.st_ino)).c_str(), 1);
        V4l2Settings s = settings("GREY");
        s.gain = 1000;  // clamped to the driver's 255, with a warning
        V4l2Source src(s);
        return src.open().empty() ? 0 : 4;
    });
    ASSERT_EQ(code, 0);
    const std::string err = testsupport::readText(base + ".err"), out = testsupport::readText(base + ".out");
    fs::remove(base + ".err");
    fs::remove(base + ".out");
    EXPECT_EQ(out, "") << "nothing on stdout";
    EXPECT_NE(err.find("<4>warning [v4l2] " + kDev +
                       "[left]: gain (V4L2_CID_GAIN) 1000 is outside the driver's 0..255"),
              std::string::npos)
        << err;
    EXPECT_NE(err.find("<6>info  [v4l2] " + kDev + "[left]: streaming 64x48 GREY"), std::string::npos) << err;
}

TEST_F(V4l2Fake, WarnsOnceForControlsTheDriverLacks) {
    LogCapture log;
    cam.configure(kDev + " 64x48 GREY 30 controls=none timeperframe=0");
    V4l2Settings s = settings("GREY");
    s.exposure100us = 250;
    s.gain = 10;
    s.frameRateHz = 60;
    V4l2Source src(s);
    ASSERT_EQ(src.open(), "") << "a missing control is worth a warning, not a refusal";
    EXPECT_EQ(log.count("sets exposure"), 1);
    EXPECT_EQ(log.count("sets gain"), 1);
    EXPECT_EQ(log.count("frame rate be set"), 1);
    src.close();
    ASSERT_EQ(src.open(), "");
    EXPECT_EQ(log.count("sets exposure"), 1) << "a reconnect must not repeat the warnings";
}

TEST_F(V4l2Fake, GrantedFrameRateDifferentIsWarnedAndDriverRateReported) {
    LogCapture log;
    cam.configure(kDev + " 64x48 GREY 30 grant_fps=15");
    V4l2Settings s = settings("GREY");
    s.frameRateHz = 60;
    V4l2Source src(s);
    ASSERT_EQ(src.open(), "");
    EXPECT_EQ(log.count("granted 15 fps"), 1);
    src.close();
    cam.configure(kDev + " 64x48 GREY 42");
    V4l2Source fallback(settings("GREY"));
    EXPECT_EQ(fallback.format().nominalFps, 0.0);
    ASSERT_EQ(fallback.open(), "");
    EXPECT_NEAR(fallback.format().nominalFps, 42.0, 1e-9) << "no configured rate: the driver's";
}

// ---- two cameras at once ----

TEST_F(V4l2Fake, TwoCamerasOnTwoThreads) {
    cam.configure(kDev + " 64x48 GREY 200\n/dev/hotgauge-fake1 64x48 Y16 200 drop=4");
    V4l2Settings r = settings("Y16");
    r.devicePath = "/dev/hotgauge-fake1";
    r.side = Side::Right;
    V4l2Source left(settings("GREY")), right(r);
    EXPECT_EQ(right.name(), "/dev/hotgauge-fake1[right]");
    ASSERT_EQ(left.open(), "");
    ASSERT_EQ(right.open(), "");
    auto run = [](V4l2Source* src, int* bad) {
        cv::Mat out = allocate(*src);
        for (int i = 0; i < 30; ++i) {
            FrameInfo info;
            std::string detail;
            if (src->grab(out, info, kLong, detail) != GrabStatus::Frame ||
                patternError(out, static_cast<std::uint32_t>(info.sequence)) != 0.0)
                ++*bad;
        }
    };
    int badLeft = 0, badRight = 0;
    std::thread a(run, &left, &badLeft), b(run, &right, &badRight);
    a.join();
    b.join();
    EXPECT_EQ(badLeft, 0);
    EXPECT_EQ(badRight, 0);
    EXPECT_EQ(left.counters().droppedFrames, 0);
    EXPECT_EQ(right.counters().droppedFrames, 1);
}

// ---- the kernel's own virtual driver, where it exists ----

TEST(V4l2Vivid, StreamsFromTheVividDriver) {
    std::string path;
    for (int i = 0; i < 64 && path.empty(); ++i) {
        const std::string p = "/dev/video" + std::to_string(i);
        const int fd = ::open(p.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
        if (fd < 0) continue;
        v4l2_capability cap{};
        const std::uint32_t want = V4L2_CAP_VIDEO_CAPTURE;
        if (::ioctl(fd, VIDIOC_QUERYCAP, &cap) == 0 &&
            std::string(reinterpret_cast<char*>(cap.driver)) == "vivid" &&
            (((cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities) & want))
            path = p;
        ::close(fd);
    }
    if (path.empty()) GTEST_SKIP() << "no vivid device (modprobe vivid)";
    V4l2Settings s;
    s.devicePath = path;
    s.widthPx = 640;
    s.heightPx = 480;
    s.pixelFormat = "YUYV";
    V4l2Source src(s);
    ASSERT_EQ(src.open(), "");
    cv::Mat out = allocate(src);
    std::int64_t lastSeq = -1, lastNs = 0;
    for (int i = 0; i < 10; ++i) {
        const Grabbed g = grabOne(src, out);
        ASSERT_EQ(g.status, GrabStatus::Frame) << g.detail;
        EXPECT_GT(g.info.sequence, lastSeq);
        EXPECT_GT(g.info.monoNs, lastNs);
        EXPECT_LE(g.info.monoNs, monoNow());
        lastSeq = g.info.sequence;
        lastNs = g.info.monoNs;
    }
}

}  // namespace
}  // namespace hotgauge::io
