// V4L2 capture through the kernel API: QUERYCAP, S_FMT checked, S_PARM, controls, mmap streaming.
#include "io/v4l2_source.h"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>
#include <opencv2/imgcodecs.hpp>

#include "core/check.h"
#include "io/log.h"
#include "io/mono_clock.h"

namespace hotgauge::io {
namespace {

constexpr std::uint32_t kGrey = V4L2_PIX_FMT_GREY;
constexpr std::uint32_t kY16 = V4L2_PIX_FMT_Y16;
constexpr std::uint32_t kYuyv = V4L2_PIX_FMT_YUYV;
constexpr std::uint32_t kMjpg = V4L2_PIX_FMT_MJPEG;

static_assert(std::endian::native == std::endian::little, "Y16 is little-endian and is copied as it is");

std::string fourccText(std::uint32_t f) {
    std::string s;
    for (int i = 0; i < 4; ++i) s += static_cast<char>((f >> (8 * i)) & 0xFF);
    while (!s.empty() && s.back() == ' ') s.pop_back();
    return s;
}

std::uint32_t parseFourcc(const std::string& name) {
    if (name == "GREY") return kGrey;
    if (name == "Y16" || name == "Y16 ") return kY16;
    if (name == "YUYV") return kYuyv;
    if (name == "MJPG" || name == "MJPEG") return kMjpg;
    return 0;
}

// A signal (the daemon's SIGTERM handler, a profiler) must not turn into a lost camera.
int xioctl(int fd, unsigned long request, void* arg) {
    int r;
    do {
        r = ::ioctl(fd, request, arg);
    } while (r < 0 && errno == EINTR);
    return r;
}

std::string errnoText(int e) { return std::string(std::strerror(e)); }

}  // namespace

std::string checkV4l2Settings(const V4l2Settings& s) {
    if (s.devicePath.empty()) return "V4L2 camera: no device path";
    const std::string who = s.devicePath + "[" + sideName(s.side) + "]";
    if (parseFourcc(s.pixelFormat) == 0)
        return who + ": pixel format '" + s.pixelFormat + "' is not one of GREY, Y16, YUYV, MJPG";
    if (s.widthPx <= 0 || s.heightPx <= 0 || s.widthPx > 16384 || s.heightPx > 16384)
        return who + ": size " + std::to_string(s.widthPx) + "x" + std::to_string(s.heightPx) +
               " is not 1..16384";
    if (!(s.frameRateHz >= 0.0 && s.frameRateHz <= 10000.0))
        return who + ": frame rate " + std::to_string(s.frameRateHz) + " Hz is not 0..10000";
    if (s.bufferCount < 2 || s.bufferCount > 32)
        return who + ": buffer count " + std::to_string(s.bufferCount) + " is not 2..32";
    if (s.exposure100us < -1 || s.gain < -1) return who + ": exposure and gain are -1 (leave) or >= 0";
    return "";
}

V4l2Source::V4l2Source(V4l2Settings settings)
    : settings_(std::move(settings)),
      name_(settings_.devicePath + "[" + sideName(settings_.side) + "]"),
      fourcc_(parseFourcc(settings_.pixelFormat)),
      cvType_(fourcc_ == kY16 ? CV_16UC1 : CV_8UC1),
      log_(moduleLogger("v4l2")) {}

V4l2Source::~V4l2Source() { close(); }

FrameFormat V4l2Source::format() const {
    FrameFormat f;
    f.size = cv::Size(settings_.widthPx, settings_.heightPx);
    f.type = cvType_;
    f.nominalFps = settings_.frameRateHz > 0.0 ? settings_.frameRateHz : driverFps_;
    return f;
}

std::string V4l2Source::open() {
    if (fd_ >= 0) return name_ + ": already open";
    if (const std::string bad = checkV4l2Settings(settings_); !bad.empty()) return bad;
    if (!clockRefused_.empty()) return clockRefused_;
    const std::string error = openDevice();
    if (!error.empty()) {
        close();
        return error;
    }
    ++counters_.opens;
    return "";
}

std::string V4l2Source::openDevice() {
    fd_ = ::open(settings_.devicePath.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
    if (fd_ < 0) {
        const int e = errno;
        std::string hint;
        if (e == ENOENT || e == ENODEV || e == ENXIO) hint = " (camera unplugged or not connected?)";
        if (e == EACCES || e == EPERM) hint = " (add the service user to the 'video' group)";
        if (e == EBUSY) hint = " (another program is using the camera)";
        return name_ + ": cannot open: " + errnoText(e) + hint;
    }

    v4l2_capability cap{};
    if (xioctl(fd_, VIDIOC_QUERYCAP, &cap) < 0) {
        const int e = errno;
        return name_ + ": VIDIOC_QUERYCAP failed: " + errnoText(e) +
               (e == ENOTTY ? " (not a V4L2 device)" : "");
    }
    // A driver with several nodes reports the whole device in `capabilities` and this node in
    // device_caps; only the node's own capabilities say what this fd can do.
    const std::uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
    const std::string card(reinterpret_cast<const char*>(cap.card),
                           strnlen(reinterpret_cast<const char*>(cap.card), sizeof cap.card));
    const std::string driver(reinterpret_cast<const char*>(cap.driver),
                             strnlen(reinterpret_cast<const char*>(cap.driver), sizeof cap.driver));
    if (!(caps & V4L2_CAP_VIDEO_CAPTURE)) {
        if (caps & V4L2_CAP_VIDEO_CAPTURE_MPLANE)
            return name_ + ": '" + card + "' (" + driver +
                   ") offers only the multi-planar API, which is not supported";
        return name_ + ": '" + card + "' (" + driver +
               ") is not a video capture device (metadata node? try the other /dev/video* of this camera)";
    }
    if (!(caps & V4L2_CAP_STREAMING))
        return name_ + ": '" + card + "' (" + driver + ") does not support streaming I/O";

    std::string error;
    if (!setFormat(error)) return error;
    setFrameRate();
    setControls();
    if (!startStreaming(error)) return error;

    haveSequence_ = false;
    loggedError_ = loggedShort_ = loggedJpeg_ = loggedBogus_ = loggedDrop_ = loggedReset_ = false;
    lostDetail_.clear();
    log_->info("{}: streaming {}x{} {} at {:.3g} fps, {} buffers ('{}', driver {})", name_, settings_.widthPx,
               settings_.heightPx, fourccText(fourcc_), format().nominalFps, buffers_.size(), card, driver);
    return "";
}

bool V4l2Source::setFormat(std::string& error) {
    v4l2_format fmt{};
    fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    fmt.fmt.pix.width = static_cast<std::uint32_t>(settings_.widthPx);
    fmt.fmt.pix.height = static_cast<std::uint32_t>(settings_.heightPx);
    fmt.fmt.pix.pixelformat = fourcc_;
    fmt.fmt.pix.field = V4L2_FIELD_NONE;
    if (xioctl(fd_, VIDIOC_S_FMT, &fmt) < 0) {
        const int e = errno;
        error = name_ + ": VIDIOC_S_FMT failed: " + errnoText(e) +
                (e == EBUSY ? " (another program is streaming from it)" : "");
        return false;
    }
    // S_FMT adjusts instead of failing: what came back is what the camera will send.
    const auto& pix = fmt.fmt.pix;
    if (static_cast<int>(pix.width) != settings_.widthPx ||
        static_cast<int>(pix.height) != settings_.heightPx || pix.pixelformat != fourcc_) {
        error = name_ + ": asked for " + std::to_string(settings_.widthPx) + "x" +
                std::to_string(settings_.heightPx) + " " + fourccText(fourcc_) + ", the driver granted " +
                std::to_string(pix.width) + "x" + std::to_string(pix.height) + " " +
                fourccText(pix.pixelformat) +
                "; configure a size and pixel format the camera offers (v4l2-ctl -d " + settings_.devicePath +
                " --list-formats-ext)";
        return false;
    }
    if (pix.field != V4L2_FIELD_NONE && pix.field != V4L2_FIELD_ANY) {
        error = name_ + ": the driver grants only interlaced frames (field " + std::to_string(pix.field) +
                "); a progressive camera is needed";
        return false;
    }
    const std::uint32_t bpp = fourcc_ == kGrey ? 1 : (fourcc_ == kMjpg ? 0 : 2);
    const std::uint32_t minLine = bpp * pix.width;
    bytesPerLine_ = pix.bytesperline == 0 ? minLine : pix.bytesperline;
    if (bpp != 0 && bytesPerLine_ < minLine) {
        error = name_ + ": the driver reports " + std::to_string(pix.bytesperline) +
                " bytes per line, less than the " + std::to_string(minLine) + " a row of " +
                fourccText(fourcc_) + " needs";
        return false;
    }
    return true;
}

void V4l2Source::setFrameRate() {
    v4l2_streamparm parm{};
    parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    driverFps_ = 0.0;
    const bool haveParm = xioctl(fd_, VIDIOC_G_PARM, &parm) == 0;
    const bool canSet = haveParm && (parm.parm.capture.capability & V4L2_CAP_TIMEPERFRAME);
    auto fpsOf = [](const v4l2_fract& f) {
        return f.numerator == 0 ? 0.0 : static_cast<double>(f.denominator) / f.numerator;
    };
    if (haveParm) driverFps_ = fpsOf(parm.parm.capture.timeperframe);
    if (settings_.frameRateHz <= 0.0) return;
    if (!canSet) {
        if (!warnedControls_)
            log_->warn(
                "{}: the driver does not let the frame rate be set (no V4L2_CAP_TIMEPERFRAME); the "
                "configured {} fps is not applied, the camera runs at {:.3g} fps",
                name_, settings_.frameRateHz, driverFps_);
        return;
    }
    // A whole rate as 1/fps exactly; a fractional one (29.97) to a thousandth.
    const double fps = settings_.frameRateHz;
    if (std::abs(fps - std::round(fps)) < 1e-9) {
        parm.parm.capture.timeperframe = {1, static_cast<std::uint32_t>(std::lround(fps))};
    } else {
        parm.parm.capture.timeperframe = {1000, static_cast<std::uint32_t>(std::lround(fps * 1000.0))};
    }
    if (xioctl(fd_, VIDIOC_S_PARM, &parm) < 0) {
        if (!warnedControls_)
            log_->warn("{}: VIDIOC_S_PARM for {} fps failed: {}", name_, fps, errnoText(errno));
        return;
    }
    driverFps_ = fpsOf(parm.parm.capture.timeperframe);
    if (std::abs(driverFps_ - fps) > 0.005 * fps && !warnedControls_)
        log_->warn("{}: asked for {} fps, the driver granted {:.4g} fps", name_, fps, driverFps_);
}

bool V4l2Source::setControl(std::uint32_t id, const char* what, int value, bool warnIfMissing) {
    v4l2_queryctrl q{};
    q.id = id;
    if (xioctl(fd_, VIDIOC_QUERYCTRL, &q) < 0 || (q.flags & V4L2_CTRL_FLAG_DISABLED)) {
        if (warnIfMissing && !warnedControls_)
            log_->warn("{}: the configuration sets {} but the driver has no such control; left as it is",
                       name_, what);
        return false;
    }
    if (value < q.minimum || value > q.maximum) {
        const int clamped = std::clamp(value, q.minimum, q.maximum);
        if (!warnedControls_)
            log_->warn("{}: {} {} is outside the driver's {}..{}; using {}", name_, what, value, q.minimum,
                       q.maximum, clamped);
        value = clamped;
    }
    v4l2_control c{};
    c.id = id;
    c.value = value;
    if (xioctl(fd_, VIDIOC_S_CTRL, &c) < 0) {
        if (!warnedControls_)
            log_->warn("{}: setting {} to {} failed: {}", name_, what, value, errnoText(errno));
        return false;
    }
    return true;
}

void V4l2Source::setControls() {
    if (settings_.exposure100us >= 0) {
        // UVC cameras ignore (or refuse) an absolute exposure while their auto exposure runs.
        setControl(V4L2_CID_EXPOSURE_AUTO, "auto exposure (to manual)", V4L2_EXPOSURE_MANUAL, false);
        setControl(V4L2_CID_EXPOSURE_ABSOLUTE, "exposure (V4L2_CID_EXPOSURE_ABSOLUTE)",
                   settings_.exposure100us, true);
    }
    if (settings_.gain >= 0) {
        setControl(V4L2_CID_AUTOGAIN, "auto gain (off)", 0, false);
        setControl(V4L2_CID_GAIN, "gain (V4L2_CID_GAIN)", settings_.gain, true);
    }
    warnedControls_ = true;
}

bool V4l2Source::startStreaming(std::string& error) {
    v4l2_requestbuffers req{};
    req.count = static_cast<std::uint32_t>(settings_.bufferCount);
    req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    req.memory = V4L2_MEMORY_MMAP;
    if (xioctl(fd_, VIDIOC_REQBUFS, &req) < 0) {
        const int e = errno;
        error = name_ + ": VIDIOC_REQBUFS (mmap) failed: " + errnoText(e) +
                (e == EBUSY ? " (another program holds the camera's buffers)" : "");
        return false;
    }
    if (req.count < 2) {
        error = name_ + ": the driver granted " + std::to_string(req.count) +
                " buffers; streaming needs at least 2";
        return false;
    }
    const std::size_t minBytes =
        fourcc_ == kMjpg ? 4
                         : static_cast<std::size_t>(bytesPerLine_) * (settings_.heightPx - 1) +
                               static_cast<std::size_t>(settings_.widthPx) * (fourcc_ == kGrey ? 1 : 2);
    buffers_.reserve(req.count);
    for (std::uint32_t i = 0; i < req.count; ++i) {
        v4l2_buffer b{};
        b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        b.memory = V4L2_MEMORY_MMAP;
        b.index = i;
        if (xioctl(fd_, VIDIOC_QUERYBUF, &b) < 0) {
            error = name_ + ": VIDIOC_QUERYBUF " + std::to_string(i) + " failed: " + errnoText(errno);
            return false;
        }
        // The timestamp clock is a property of the queue, visible before the first frame.
        if ((b.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) != V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC) {
            error = name_ + ": the driver's timestamps are not CLOCK_MONOTONIC (buffer flags 0x" +
                    fmt::format("{:x}", b.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) +
                    "); frames of the two cameras could not be paired in time";
            return false;
        }
        if (b.length < minBytes) {
            error = name_ + ": buffer " + std::to_string(i) + " holds " + std::to_string(b.length) +
                    " bytes, a frame needs " + std::to_string(minBytes);
            return false;
        }
        void* p = ::mmap(nullptr, b.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, b.m.offset);
        if (p == MAP_FAILED) {
            error = name_ + ": mmap of buffer " + std::to_string(i) + " failed: " + errnoText(errno);
            return false;
        }
        buffers_.push_back({p, b.length});
    }
    queued_.assign(buffers_.size(), false);
    for (std::uint32_t i = 0; i < buffers_.size(); ++i) {
        if (!requeue(i)) {
            error = name_ + ": VIDIOC_QBUF " + std::to_string(i) + " failed: " + errnoText(errno);
            return false;
        }
    }
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (xioctl(fd_, VIDIOC_STREAMON, &type) < 0) {
        error = name_ + ": VIDIOC_STREAMON failed: " + errnoText(errno);
        return false;
    }
    streaming_ = true;
    return true;
}

void V4l2Source::close() {
    if (fd_ < 0) return;
    // Every step runs even when the device has gone (each then fails with ENODEV): the mappings
    // and the descriptor are ours to release whatever the kernel says.
    if (streaming_) {
        int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        (void)xioctl(fd_, VIDIOC_STREAMOFF, &type);
        streaming_ = false;
    }
    for (const Mapping& m : buffers_) ::munmap(m.start, m.length);
    if (!buffers_.empty()) {
        v4l2_requestbuffers req{};
        req.count = 0;
        req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        req.memory = V4L2_MEMORY_MMAP;
        (void)xioctl(fd_, VIDIOC_REQBUFS, &req);
    }
    buffers_.clear();
    queued_.clear();
    ::close(fd_);
    fd_ = -1;
}

bool V4l2Source::requeue(std::uint32_t index) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = index;
    if (xioctl(fd_, VIDIOC_QBUF, &b) < 0) return false;
    queued_[index] = true;
    return true;
}

GrabStatus V4l2Source::lose(std::string why, std::string& detail) {
    if (lostDetail_.empty()) log_->warn("{}: camera lost: {}", name_, why);
    lostDetail_ = why;
    detail = std::move(why);
    return GrabStatus::Lost;
}

GrabStatus V4l2Source::skip(std::int64_t V4l2Counters::*counter, std::string why, std::string& detail) {
    ++(v4l2Counters_.*counter);
    ++counters_.errorFrames;
    bool* logged = counter == &V4l2Counters::errorBuffers   ? &loggedError_
                   : counter == &V4l2Counters::shortBuffers ? &loggedShort_
                   : counter == &V4l2Counters::badJpeg      ? &loggedJpeg_
                                                            : &loggedBogus_;
    if (!*logged) {
        log_->warn("{}: {}; further ones are counted, not logged", name_, why);
        *logged = true;
    }
    detail = std::move(why);
    return GrabStatus::Skipped;
}

std::int64_t V4l2Source::trackSequence(std::uint32_t raw) {
    if (!haveSequence_) {
        haveSequence_ = true;
        sequence_ = raw;
    } else {
        // Unsigned difference: a wrap from 2^32-1 to 0 is a step of 1, not a jump back.
        const std::uint32_t step = raw - lastRawSequence_;
        if (step == 0 || step > 0x80000000u) {
            if (!loggedReset_)
                log_->warn("{}: sequence went from {} to {}; not counted as drops", name_, lastRawSequence_,
                           raw);
            loggedReset_ = true;
            sequence_ += 1;
        } else {
            if (step > 1) {
                counters_.droppedFrames += step - 1;
                if (!loggedDrop_)
                    log_->info(
                        "{}: the driver dropped {} frame(s) before sequence {}; further drops are counted",
                        name_, step - 1, raw);
                loggedDrop_ = true;
            }
            sequence_ += step;
        }
    }
    lastRawSequence_ = raw;
    return sequence_;
}

GrabStatus V4l2Source::grab(cv::Mat& out, FrameInfo& info, int timeoutMs, std::string& detail) {
    if (fd_ < 0) {
        detail = "not open";
        return GrabStatus::Lost;
    }
    if (!lostDetail_.empty()) {
        detail = lostDetail_;
        return GrabStatus::Lost;
    }
    if (out.rows != settings_.heightPx || out.cols != settings_.widthPx || out.type() != cvType_) {
        HG_ASSERT(false, "grab() needs `out` allocated with format()");
    }
    const std::int64_t deadlineNs =
        monoNowNs() + static_cast<std::int64_t>(std::max(timeoutMs, 0)) * 1'000'000;
    for (;;) {
        const std::int64_t leftNs = std::max<std::int64_t>(0, deadlineNs - monoNowNs());
        pollfd p{fd_, POLLIN, 0};
        const int r = ::poll(&p, 1, static_cast<int>((leftNs + 999'999) / 1'000'000));
        if (r < 0) {
            if (errno == EINTR) continue;
            return lose("poll failed: " + errnoText(errno), detail);
        }
        if (r == 0) return GrabStatus::Timeout;
        if (p.revents & (POLLERR | POLLHUP | POLLNVAL)) {
            // The kernel says POLLERR|POLLHUP once the device is unregistered (unplug), POLLERR alone
            // when the queue is in error; either way this stream cannot continue.
            return lose(std::string("poll reported") + ((p.revents & POLLERR) ? " POLLERR" : "") +
                            ((p.revents & POLLHUP) ? " POLLHUP" : "") +
                            ((p.revents & POLLNVAL) ? " POLLNVAL" : "") + " (device unplugged or failed)",
                        detail);
        }
        if (!(p.revents & POLLIN)) continue;

        v4l2_buffer b{};
        b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        b.memory = V4L2_MEMORY_MMAP;
        if (xioctl(fd_, VIDIOC_DQBUF, &b) < 0) {
            if (errno == EAGAIN) continue;
            return lose("VIDIOC_DQBUF failed: " + errnoText(errno), detail);
        }
        if (b.index >= buffers_.size() || !queued_[b.index])
            return skip(
                &V4l2Counters::bogusBuffers,
                "the driver returned buffer " + std::to_string(b.index) + ", which was not queued; ignored",
                detail);
        queued_[b.index] = false;

        if ((b.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) != V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC) {
            (void)requeue(b.index);
            clockRefused_ = name_ +
                            ": a buffer came stamped with a clock other than CLOCK_MONOTONIC (flags 0x" +
                            fmt::format("{:x}", b.flags) + "); this camera's timestamps cannot be paired";
            return lose(clockRefused_, detail);
        }
        info.sequence = trackSequence(b.sequence);
        info.monoNs = static_cast<std::int64_t>(b.timestamp.tv_sec) * 1'000'000'000 +
                      static_cast<std::int64_t>(b.timestamp.tv_usec) * 1'000;

        GrabStatus status = GrabStatus::Frame;
        std::string why;
        if (b.flags & V4L2_BUF_FLAG_ERROR) {
            status =
                skip(&V4l2Counters::errorBuffers,
                     "the driver flagged buffer of sequence " + std::to_string(b.sequence) + " as corrupt",
                     detail);
        } else {
            const std::size_t bytes = std::min<std::size_t>(b.bytesused, buffers_[b.index].length);
            if (!convert(static_cast<const std::uint8_t*>(buffers_[b.index].start), bytes, out, why)) {
                status = skip(fourcc_ == kMjpg ? &V4l2Counters::badJpeg : &V4l2Counters::shortBuffers,
                              why + " (sequence " + std::to_string(b.sequence) + ")", detail);
            }
        }
        // A buffer that cannot go back leaves the driver fewer to fill: the stream is failing. This
        // frame is still good; the next grab() reports the loss.
        if (!requeue(b.index)) lostDetail_ = "VIDIOC_QBUF failed: " + errnoText(errno);
        if (status == GrabStatus::Frame) ++counters_.frames;
        return status;
    }
}

bool V4l2Source::convert(const std::uint8_t* data, std::size_t bytes, cv::Mat& out, std::string& why) {
    const int w = settings_.widthPx, h = settings_.heightPx;
    if (fourcc_ == kMjpg) {
        if (bytes < 4 || data[0] != 0xFF || data[1] != 0xD8) {
            why = "MJPG data does not start with a JPEG SOI marker";
            return false;
        }
        // Some cameras pad the payload after the EOI marker; a frame cut short has no EOI at all.
        std::size_t end = bytes;
        while (end > 2 && data[end - 1] == 0) --end;
        if (end < 4 || data[end - 2] != 0xFF || data[end - 1] != 0xD9) {
            why = "MJPG frame is truncated (no EOI marker)";
            return false;
        }
        // imdecode with a destination calls create() on it: same size and type reuse its memory,
        // anything else would allocate. A shallow copy keeps a wrong-sized JPEG from touching `out`.
        cv::Mat into = out;
        try {
            const cv::Mat buf(1, static_cast<int>(end), CV_8UC1, const_cast<std::uint8_t*>(data));
            cv::imdecode(buf, cv::IMREAD_GRAYSCALE | cv::IMREAD_IGNORE_ORIENTATION, &into);
        } catch (const cv::Exception& e) {
            why = std::string("MJPG frame does not decode: ") + e.what();
            return false;
        }
        if (into.empty()) {
            why = "MJPG frame does not decode";
            return false;
        }
        if (into.data != out.data) {
            why = "MJPG frame is " + std::to_string(into.cols) + "x" + std::to_string(into.rows) +
                  ", expected " + std::to_string(w) + "x" + std::to_string(h);
            return false;
        }
        return true;
    }
    const std::size_t rowBytes = static_cast<std::size_t>(w) * (fourcc_ == kGrey ? 1 : 2);
    const std::size_t need = static_cast<std::size_t>(bytesPerLine_) * (h - 1) + rowBytes;
    if (bytes < need) {
        why = "short buffer: " + std::to_string(bytes) + " bytes, a frame needs " + std::to_string(need);
        return false;
    }
    for (int y = 0; y < h; ++y) {
        const std::uint8_t* src = data + static_cast<std::size_t>(bytesPerLine_) * y;
        if (fourcc_ == kYuyv) {
            // Y0 U Y1 V: the luma is every other byte; the camera's grey image without chroma.
            std::uint8_t* dst = out.ptr<std::uint8_t>(y);
            for (int x = 0; x < w; ++x) dst[x] = src[2 * x];
        } else {
            std::memcpy(out.ptr(y), src, rowBytes);
        }
    }
    return true;
}

FrameSourcePtr makeV4l2Source(const V4l2Settings& settings) { return std::make_unique<V4l2Source>(settings); }

}  // namespace hotgauge::io
