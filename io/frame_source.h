// One camera's stream of frames behind one small interface: a V4L2 device, a recording replayed,
// or the synthetic station rendered live. The daemon's capture stage drives any of them the same
// way; the config picks which.
//
// Thread-bound: one capture thread opens, grabs and closes a source. Sources report counters
// through a snapshot the capture thread copies out (see FrameSourceCounters).
#pragma once

#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "core/side.h"

namespace hotgauge::io {

// What a source delivers: every frame of the stream is converted into this, the size and type
// of the buffers the capture stage preallocates (CV_8UC1 or CV_16UC1).
struct FrameFormat {
    cv::Size size;
    int type = CV_8UC1;
    double nominalFps = 0.0;  // the rate the source expects to deliver (stall detection, pacing)
    // A live source (a camera, the synthetic station, a replay at its recorded pace) cannot wait:
    // when downstream is full the capture stage drops its oldest frame, and its timestamps are
    // this host's CLOCK_MONOTONIC now (so latency is measured from them). A replay as fast as
    // possible is not live: the capture stage waits for room instead, and drops nothing.
    bool live = true;
};

enum class GrabStatus {
    Frame,    // `out` holds a new frame, `info` describes it
    Timeout,  // nothing within the timeout (the caller decides when that is a stall)
    Skipped,  // a frame came but could not be used (error buffer, broken data); counted, carry on
    Lost,     // the device is gone (unplugged, I/O error): close() and open() again later
    End,      // a finite source (replay without loop) has delivered everything
};

[[nodiscard]] constexpr const char* grabStatusName(GrabStatus s) {
    switch (s) {
        case GrabStatus::Frame:
            return "frame";
        case GrabStatus::Timeout:
            return "timeout";
        case GrabStatus::Skipped:
            return "skipped";
        case GrabStatus::Lost:
            return "lost";
        case GrabStatus::End:
            return "end";
    }
    return "?";
}

struct FrameInfo {
    std::int64_t sequence = 0;  // the source's frame counter since its stream start; gaps = drops
    std::int64_t monoNs = 0;    // exposure timestamp on CLOCK_MONOTONIC (the kernel's, for V4L2)
};

// Cumulative since the source object was made (they survive close/open).
struct FrameSourceCounters {
    std::int64_t frames = 0;         // delivered as GrabStatus::Frame
    std::int64_t droppedFrames = 0;  // sequence gaps the source saw (frames the driver never gave)
    std::int64_t errorFrames = 0;    // delivered as Skipped (error buffers, undecodable data)
    std::int64_t opens = 0;          // successful open() calls
};

class FrameSource {
  public:
    virtual ~FrameSource() = default;

    // Identity for logs and status: "/dev/video0[left]", "replay:DIR[right]", "synthetic[left]".
    [[nodiscard]] virtual std::string name() const = 0;
    // The format every grab() delivers; valid before open() (it is what the config asks for).
    [[nodiscard]] virtual FrameFormat format() const = 0;
    // Starts the stream. "" or a message saying what is wrong and what to do. May be called again
    // after close() (reconnect); must not leak descriptors or memory over any number of cycles.
    [[nodiscard]] virtual std::string open() = 0;
    virtual void close() = 0;
    [[nodiscard]] virtual bool isOpen() const = 0;
    // Waits at most timeoutMs for the next frame and writes it into `out`, which the caller
    // allocated with format() (a source never reallocates it). `detail` gets a short reason for
    // Skipped and Lost.
    [[nodiscard]] virtual GrabStatus grab(cv::Mat& out, FrameInfo& info, int timeoutMs,
                                          std::string& detail) = 0;
    [[nodiscard]] virtual FrameSourceCounters counters() const = 0;
};

using FrameSourcePtr = std::unique_ptr<FrameSource>;

}  // namespace hotgauge::io
