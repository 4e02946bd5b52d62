// A V4L2 camera as a FrameSource: mmap streaming through the kernel API, granted format checked,
// kernel CLOCK_MONOTONIC timestamps, sequence gaps counted as drops (docs/cameras.md).
//
// Thread-bound: one capture thread opens, grabs and closes it. No allocation per frame for the raw
// formats (GREY, Y16, YUYV); MJPG decoding allocates inside libjpeg.
#pragma once

#include <spdlog/logger.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "io/frame_source.h"

namespace hotgauge::io {

struct V4l2Settings {
    std::string devicePath;  // "/dev/video0", or a /dev/v4l/by-id/ link (stable over replugs)
    Side side = Side::Left;
    int widthPx = 0;  // the size the driver must grant exactly
    int heightPx = 0;
    std::string pixelFormat = "GREY";  // GREY, Y16, YUYV or MJPG (MJPEG accepted); Y16 gives CV_16UC1
    double frameRateHz = 0.0;          // asked with VIDIOC_S_PARM; 0 = leave the driver's rate
    int exposure100us = -1;            // V4L2_CID_EXPOSURE_ABSOLUTE (unit 100 µs); -1 = leave as it is
    int gain = -1;                     // V4L2_CID_GAIN (driver units); -1 = leave as it is
    int bufferCount = 4;               // mmap buffers asked for (the driver may grant another count)
};

// "" or what is wrong with the settings themselves (no device is touched).
[[nodiscard]] std::string checkV4l2Settings(const V4l2Settings& s);

// Why frames were Skipped, beyond FrameSourceCounters::errorFrames (their sum).
struct V4l2Counters {
    std::int64_t errorBuffers = 0;  // the driver flagged V4L2_BUF_FLAG_ERROR (e.g. lost USB packets)
    std::int64_t shortBuffers = 0;  // bytesused below what the granted format needs
    std::int64_t badJpeg = 0;       // MJPG data that is not a whole JPEG of the configured size
    std::int64_t bogusBuffers = 0;  // VIDIOC_DQBUF returned an index this source had not queued
};

class V4l2Source final : public FrameSource {
  public:
    explicit V4l2Source(V4l2Settings settings);
    ~V4l2Source() override;
    V4l2Source(const V4l2Source&) = delete;
    V4l2Source& operator=(const V4l2Source&) = delete;

    [[nodiscard]] std::string name() const override { return name_; }
    // nominalFps: frameRateHz when set, else the driver's rate once open() has read it (0 before).
    [[nodiscard]] FrameFormat format() const override;
    [[nodiscard]] std::string open() override;
    void close() override;
    [[nodiscard]] bool isOpen() const override { return fd_ >= 0; }
    // On Skipped and Lost the content of `out` is unspecified.
    [[nodiscard]] GrabStatus grab(cv::Mat& out, FrameInfo& info, int timeoutMs, std::string& detail) override;
    [[nodiscard]] FrameSourceCounters counters() const override { return counters_; }
    [[nodiscard]] V4l2Counters v4l2Counters() const { return v4l2Counters_; }
    [[nodiscard]] const V4l2Settings& settings() const { return settings_; }

  private:
    struct Mapping {
        void* start = nullptr;
        std::size_t length = 0;
    };

    std::string openDevice();
    bool setFormat(std::string& error);
    void setFrameRate();
    void setControls();
    bool setControl(std::uint32_t id, const char* what, int value, bool warnIfMissing);
    bool startStreaming(std::string& error);
    GrabStatus lose(std::string why, std::string& detail);
    GrabStatus skip(std::int64_t V4l2Counters::*counter, std::string why, std::string& detail);
    [[nodiscard]] bool requeue(std::uint32_t index);
    bool convert(const std::uint8_t* data, std::size_t bytes, cv::Mat& out, std::string& why);
    std::int64_t trackSequence(std::uint32_t raw);

    V4l2Settings settings_;
    std::string name_;
    std::uint32_t fourcc_ = 0;
    int cvType_ = 0;
    std::shared_ptr<spdlog::logger> log_;

    int fd_ = -1;
    std::uint32_t bytesPerLine_ = 0;
    std::vector<Mapping> buffers_;
    std::vector<bool> queued_;  // which indices the driver holds (a DQBUF of another is bogus)
    bool streaming_ = false;
    double driverFps_ = 0.0;
    std::string lostDetail_;    // once the stream is lost every grab() says so until close()
    std::string clockRefused_;  // a driver that stamped a buffer with another clock is refused at open()

    bool haveSequence_ = false;
    std::uint32_t lastRawSequence_ = 0;
    std::int64_t sequence_ = 0;

    // Log a problem once per stream, not per frame; the counters carry the rest.
    bool loggedError_ = false, loggedShort_ = false, loggedJpeg_ = false, loggedBogus_ = false;
    bool loggedDrop_ = false, loggedReset_ = false;
    bool warnedControls_ = false;  // once per source object: reconnects must not repeat them

    FrameSourceCounters counters_;
    V4l2Counters v4l2Counters_;
};

[[nodiscard]] FrameSourcePtr makeV4l2Source(const V4l2Settings& settings);

}  // namespace hotgauge::io
