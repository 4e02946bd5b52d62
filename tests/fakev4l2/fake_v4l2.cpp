// LD_PRELOAD shim: fake V4L2 capture devices, so the real capture code runs without cameras.
//
// It intercepts open/open64/openat/openat64 (and their _FORTIFY_SOURCE twins), close, ioctl,
// mmap/mmap64, munmap and poll. Calls on configured device paths, and on the descriptors they
// return, are answered by an emulated capture device; everything else goes to libc untouched
// (dlsym(RTLD_NEXT)). Not emulated: read()/write() I/O, select/epoll/ppoll, the multi-planar API.
//
// Configuration: HOTGAUGE_FAKE_V4L2=FILE. Re-read when the file (or the variable) changes, checked
// at each open(): open descriptors keep the device they opened. One device per line, '#' starts a
// comment:
//
//   PATH WIDTHxHEIGHT FOURCC FPS [key=value ...]
//   /dev/video0 640x480 GREY 30 row_padding=32 drop=5,9-11
//
// FOURCC is GREY, Y16, YUYV or MJPG: the format the device starts in (G_FMT); S_FMT grants any
// of `formats` at any size 16..8192. FPS is the default frame interval (G_PARM). Keys:
//   formats=GREY,YUYV     formats offered (ENUM_FMT); default all four. A request for another is
//                         granted the first of them.
//   grant_size=WxH        S_FMT/TRY_FMT grant this size whatever is asked
//   grant_format=FOURCC   S_FMT/TRY_FMT grant this pixel format whatever is asked
//   grant_fps=F           S_PARM grants this rate whatever is asked
//   row_padding=N         bytesperline = width * bytes per pixel + N
//   jpeg_size=WxH         MJPG frames are encoded at this size (a camera that lies about it)
//   jpeg_dht=0            MJPG frames without Huffman tables, as many UVC cameras send them
//   images=DIR            frames are DIR/*.png in name order, looped (e.g. RECORDING/left of
//                         docs/formats.md), converted to the pixel format; default: the test
//                         pattern of fake_v4l2_pattern.h, which encodes the sequence number
//   seq_start=N           sequence number of a stream's first frame (e.g. 4294967290: wraps)
//   clock=monotonic|unknown|copy  timestamp flag; unknown stamps CLOCK_REALTIME (pre-3.9 drivers)
//   controls=exposure,gain|none   controls offered (exposure: EXPOSURE_AUTO + EXPOSURE_ABSOLUTE,
//                         gain: AUTOGAIN + GAIN); default both
//   timeperframe=0        no V4L2_CAP_TIMEPERFRAME (S_PARM fails with ENOTTY)
//   streaming=0           QUERYCAP without V4L2_CAP_STREAMING
// Scheduled faults, by frame number n = 0, 1, ... of each stream (STREAMON restarts it; a dropped
// frame has a number too). Sets are N, N-M or comma lists of them:
//   unplug_at=N           unplug when frame N is due ...
//   replug_after_ms=M     ... and replug M ms later (default: only the control file replugs)
//   stall_at=N stall_ms=M frame N (and all after it) come M ms late
//   drop=SET              frames never delivered: the sequence skips them
//   error=SET             frames delivered with V4L2_BUF_FLAG_ERROR
//   short=SET             frames whose bytesused is half of a frame
//   corrupt=SET           frames whose data is garbage (MJPG: no JPEG markers)
//   bogus=SET             before frame N, one DQBUF returns an index never queued (out of range)
//   once=1                scheduled faults only in the first stream after the device was configured
//
// Run time: HOTGAUGE_FAKE_V4L2_CONTROL=FILE, an append-only log of commands checked at every
// intercepted call on a fake device (and every 20 ms while a poll or blocking DQBUF waits). Each
// whole line is applied once; a file that no longer begins with the lines applied is another
// one and is applied from its start (to be sure, point the variable at a new file to start over).
//   unplug PATH           like pulling the USB cable
//   replug PATH
//   stall PATH MS         no frame for MS ms from now
//   drop PATH N | error PATH N | bogus PATH N    the next N frames dropped / flagged / preceded
//
// Unplug behaves as the kernel does once a driver unregisters its device: open() of the path fails
// with ENOENT until replug; on descriptors already open every ioctl and mmap fails with ENODEV and
// poll() reports POLLERR|POLLHUP, also after the replug (the old file stays dead); mappings stay
// valid until munmap; close() works.
//
// HOTGAUGE_FAKE_V4L2_TRACE=1 prints the opens the shim sees; configuration and control errors
// are always printed on stderr. Frames are produced lazily while the reader waits: a device
// whose reader is late delivers the next frame at once instead of dropping, so only configured
// faults make sequence gaps, however loaded the machine.
#undef _FORTIFY_SOURCE
#include <dlfcn.h>
#include <fcntl.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdarg>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <deque>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "tests/fakev4l2/fake_v4l2_pattern.h"

namespace {

using hotgauge::fakev4l2::pattern16;
using hotgauge::fakev4l2::pattern8;
using hotgauge::fakev4l2::patternChroma;

// ---- libc underneath ----

using OpenFn = int (*)(const char*, int, ...);
using OpenatFn = int (*)(int, const char*, int, ...);
using CloseFn = int (*)(int);
using IoctlFn = int (*)(int, unsigned long, ...);
using MmapFn = void* (*)(void*, size_t, int, int, int, off_t);
using MunmapFn = int (*)(void*, size_t);
using PollFn = int (*)(pollfd*, nfds_t, int);

struct Real {
    OpenFn open, open64;
    OpenatFn openat, openat64;
    CloseFn close;
    IoctlFn ioctl;
    MmapFn mmap, mmap64;
    MunmapFn munmap;
    PollFn poll;
};

template <class F>
F next(const char* symbol) {
    return reinterpret_cast<F>(dlsym(RTLD_NEXT, symbol));
}

const Real& real() {
    static const Real r{next<OpenFn>("open"),       next<OpenFn>("open64"), next<OpenatFn>("openat"),
                        next<OpenatFn>("openat64"), next<CloseFn>("close"), next<IoctlFn>("ioctl"),
                        next<MmapFn>("mmap"),       next<MmapFn>("mmap64"), next<MunmapFn>("munmap"),
                        next<PollFn>("poll")};
    return r;
}

std::int64_t nowNs(clockid_t c = CLOCK_MONOTONIC) {
    timespec t{};
    clock_gettime(c, &t);
    return static_cast<std::int64_t>(t.tv_sec) * 1'000'000'000 + t.tv_nsec;
}

void complain(const std::string& what) { std::fprintf(stderr, "hotgauge fake V4L2: %s\n", what.c_str()); }

// HOTGAUGE_FAKE_V4L2_TRACE=1: every call the shim answers, on stderr.
void trace(const char* fmt, ...) {
    static const bool on = [] {
        const char* t = std::getenv("HOTGAUGE_FAKE_V4L2_TRACE");
        return t && *t && *t != '0';
    }();
    if (!on) return;
    va_list ap;
    va_start(ap, fmt);
    std::fputs("hotgauge fake V4L2 trace: ", stderr);
    std::vfprintf(stderr, fmt, ap);
    std::fputc('\n', stderr);
    va_end(ap);
}

// ---- configuration ----

struct FrameSet {
    std::vector<std::pair<std::int64_t, std::int64_t>> ranges;
    [[nodiscard]] bool has(std::int64_t n) const {
        return std::any_of(ranges.begin(), ranges.end(),
                           [n](const auto& r) { return n >= r.first && n <= r.second; });
    }
};

std::uint32_t fourccOf(const std::string& s) {
    if (s == "GREY") return V4L2_PIX_FMT_GREY;
    if (s == "Y16") return V4L2_PIX_FMT_Y16;
    if (s == "YUYV") return V4L2_PIX_FMT_YUYV;
    if (s == "MJPG") return V4L2_PIX_FMT_MJPEG;
    return 0;
}

struct DeviceConfig {
    std::string path;
    std::uint32_t width = 0, height = 0, fourcc = 0;
    double fps = 30.0;
    std::vector<std::uint32_t> formats{V4L2_PIX_FMT_GREY, V4L2_PIX_FMT_Y16, V4L2_PIX_FMT_YUYV,
                                       V4L2_PIX_FMT_MJPEG};
    std::uint32_t grantWidth = 0, grantHeight = 0, grantFourcc = 0;
    double grantFps = 0.0;
    std::uint32_t rowPadding = 0;
    std::uint32_t jpegWidth = 0, jpegHeight = 0;
    bool jpegDht = true;
    std::string images;
    std::uint32_t seqStart = 0;
    std::uint32_t clockFlag = V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC;
    bool exposure = true, gain = true, timeperframe = true, streaming = true, once = false;
    std::int64_t unplugAt = -1, replugAfterMs = -1, stallAt = -1, stallMs = 0;
    FrameSet drop, error, shortData, corrupt, bogus;
};

bool parseSet(const std::string& v, FrameSet& out) {
    std::stringstream ss(v);
    std::string item;
    while (std::getline(ss, item, ',')) {
        const auto dash = item.find('-');
        try {
            const std::int64_t a = std::stoll(item.substr(0, dash));
            const std::int64_t b = dash == std::string::npos ? a : std::stoll(item.substr(dash + 1));
            if (a < 0 || b < a) return false;
            out.ranges.emplace_back(a, b);
        } catch (...) {
            return false;
        }
    }
    return !out.ranges.empty();
}

bool parseSize(const std::string& v, std::uint32_t& w, std::uint32_t& h) {
    return std::sscanf(v.c_str(), "%ux%u", &w, &h) == 2 && w >= 1 && h >= 1 && w <= 8192 && h <= 8192;
}

// "" or what is wrong with the line.
std::string parseLine(const std::string& line, DeviceConfig& c) {
    std::stringstream ss(line);
    std::string size, fourcc, fps;
    if (!(ss >> c.path >> size >> fourcc >> fps)) return "expected PATH WIDTHxHEIGHT FOURCC FPS";
    if (!parseSize(size, c.width, c.height)) return "bad size '" + size + "'";
    if (!(c.fourcc = fourccOf(fourcc))) return "unknown pixel format '" + fourcc + "'";
    try {
        c.fps = std::stod(fps);
    } catch (...) {
        return "bad fps '" + fps + "'";
    }
    if (!(c.fps > 0.0 && c.fps <= 10000.0)) return "fps must be in (0, 10000]";
    std::string kv;
    while (ss >> kv) {
        const auto eq = kv.find('=');
        if (eq == std::string::npos) return "expected key=value, not '" + kv + "'";
        const std::string k = kv.substr(0, eq), v = kv.substr(eq + 1);
        try {
            if (k == "formats") {
                c.formats.clear();
                std::stringstream fs(v);
                std::string f;
                while (std::getline(fs, f, ','))
                    if (std::uint32_t x = fourccOf(f))
                        c.formats.push_back(x);
                    else
                        return "unknown pixel format '" + f + "'";
                if (c.formats.empty()) return "formats is empty";
            } else if (k == "grant_size") {
                if (!parseSize(v, c.grantWidth, c.grantHeight)) return "bad grant_size";
            } else if (k == "grant_format") {
                if (!(c.grantFourcc = fourccOf(v))) return "unknown grant_format";
            } else if (k == "grant_fps") {
                c.grantFps = std::stod(v);
            } else if (k == "jpeg_size") {
                if (!parseSize(v, c.jpegWidth, c.jpegHeight)) return "bad jpeg_size";
            } else if (k == "jpeg_dht") {
                c.jpegDht = v != "0";
            } else if (k == "row_padding") {
                c.rowPadding = static_cast<std::uint32_t>(std::stoul(v));
            } else if (k == "images") {
                c.images = v;
            } else if (k == "seq_start") {
                c.seqStart = static_cast<std::uint32_t>(std::stoull(v));
            } else if (k == "clock") {
                if (v == "monotonic")
                    c.clockFlag = V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC;
                else if (v == "unknown")
                    c.clockFlag = V4L2_BUF_FLAG_TIMESTAMP_UNKNOWN;
                else if (v == "copy")
                    c.clockFlag = V4L2_BUF_FLAG_TIMESTAMP_COPY;
                else
                    return "clock is monotonic, unknown or copy";
            } else if (k == "controls") {
                c.exposure = v.find("exposure") != std::string::npos;
                c.gain = v.find("gain") != std::string::npos;
            } else if (k == "timeperframe") {
                c.timeperframe = v != "0";
            } else if (k == "streaming") {
                c.streaming = v != "0";
            } else if (k == "once") {
                c.once = v != "0";
            } else if (k == "unplug_at") {
                c.unplugAt = std::stoll(v);
            } else if (k == "replug_after_ms") {
                c.replugAfterMs = std::stoll(v);
            } else if (k == "stall_at") {
                c.stallAt = std::stoll(v);
            } else if (k == "stall_ms") {
                c.stallMs = std::stoll(v);
            } else if (k == "drop" || k == "error" || k == "short" || k == "corrupt" || k == "bogus") {
                FrameSet& s = k == "drop"      ? c.drop
                              : k == "error"   ? c.error
                              : k == "short"   ? c.shortData
                              : k == "corrupt" ? c.corrupt
                                               : c.bogus;
                if (!parseSet(v, s)) return "bad frame set '" + v + "' (N, N-M, comma separated)";
            } else {
                return "unknown key '" + k + "'";
            }
        } catch (...) {
            return "bad value in '" + kv + "'";
        }
    }
    return "";
}

// ---- devices and open files ----

struct Handle;

struct Device {
    DeviceConfig cfg;
    bool plugged = true;
    std::int64_t replugAtNs = -1;
    std::uint64_t generation = 0;  // bumped at unplug: descriptors of an older one are dead
    std::uint32_t width = 0, height = 0, fourcc = 0, bytesPerLine = 0, sizeImage = 0;
    v4l2_fract timePerFrame{1, 30};
    int exposureAuto = V4L2_EXPOSURE_APERTURE_PRIORITY, exposureAbsolute = 156, autoGain = 1, gain = 32;
    int streamsStarted = 0;
    Handle* owner = nullptr;  // the open file that holds the buffers (V4L2 allows one)
    std::int64_t stallUntilNs = 0;
    int dropsPending = 0, errorsPending = 0, bogusPending = 0;
    std::vector<std::filesystem::path> imageFiles;
    std::map<std::uint32_t, std::vector<std::uint8_t>> cache;  // frame payloads by key, for the format
    std::size_t cacheBytes = 0;
    bool warnedImages = false;

    explicit Device(DeviceConfig c) : cfg(std::move(c)) { resetFormat(); }

    void resetFormat() {
        setFormat(cfg.width, cfg.height, cfg.fourcc);
        timePerFrame = {1000, static_cast<std::uint32_t>(std::lround(cfg.fps * 1000.0))};
        exposureAuto = V4L2_EXPOSURE_APERTURE_PRIORITY;
        exposureAbsolute = 156;
        autoGain = 1;
        gain = 32;
    }
    void setFormat(std::uint32_t w, std::uint32_t h, std::uint32_t f) {
        width = w;
        height = h;
        fourcc = f;
        if (f == V4L2_PIX_FMT_MJPEG) {
            bytesPerLine = 0;
            sizeImage = w * h * 2 + 65536;  // room for any JPEG of a grey image at quality 95
        } else {
            bytesPerLine = w * (f == V4L2_PIX_FMT_GREY ? 1 : 2) + cfg.rowPadding;
            sizeImage = bytesPerLine * h;
        }
        cache.clear();
        cacheBytes = 0;
    }
    [[nodiscard]] std::int64_t periodNs() const {
        return static_cast<std::int64_t>(1e9 * timePerFrame.numerator /
                                         std::max(1u, timePerFrame.denominator));
    }
};

struct Buffer {
    bool queued = false, done = false;
    std::uint32_t bytesUsed = 0, flags = 0, sequence = 0;
    timeval stamp{};
};

struct Handle {
    int fd = -1;
    std::shared_ptr<Device> dev;
    std::uint64_t generation = 0;
    bool nonblocking = false;
    int memfd = -1;
    std::uint8_t* base = nullptr;  // the shim's own mapping of all buffers
    std::size_t stride = 0, mapped = 0;
    std::vector<Buffer> bufs;
    std::deque<std::uint32_t> incoming, outgoing;
    bool streaming = false;
    std::int64_t frameIndex = 0, nextDueNs = 0;
    bool stallDone = false, unplugDone = false, faultsOn = true;
    bool queuedSinceStreamOn = false;  // vb2: POLLERR only before the first QBUF of a stream
    int bogusPending = 0;

    [[nodiscard]] bool dead() const { return !dev->plugged || generation != dev->generation; }
};

struct State {
    std::recursive_mutex mu;
    std::map<std::string, std::shared_ptr<Device>> devices;
    std::map<int, std::unique_ptr<Handle>> handles;
    std::map<std::uintptr_t, std::size_t> mappings;  // the client's mappings of fake buffers
    std::string confPath;
    struct stat confStat {};
    std::string ctlPath;
    struct stat ctlStat {};
    std::string ctlApplied;  // the lines of the control file already applied
};

std::atomic<int> gHandles{0};  // lets every call on a real fd skip the lock
std::atomic<int> gMappings{0};

// Never destroyed: calls keep arriving from other libraries' destructors at exit.
State& state() {
    static State* s = new State;
    return *s;
}

bool sameStat(const struct stat& a, const struct stat& b) {
    return a.st_ino == b.st_ino && a.st_dev == b.st_dev && a.st_size == b.st_size &&
           a.st_mtim.tv_sec == b.st_mtim.tv_sec && a.st_mtim.tv_nsec == b.st_mtim.tv_nsec;
}

void refreshConfig(State& s) {
    const char* p = std::getenv("HOTGAUGE_FAKE_V4L2");
    if (!p || !*p) {
        s.devices.clear();
        s.confPath.clear();
        return;
    }
    struct stat sb {};
    if (stat(p, &sb) != 0) {
        if (s.confPath != p) complain(std::string("cannot read ") + p);
        s.confPath = p;
        s.confStat = {};
        s.devices.clear();
        return;
    }
    if (s.confPath == p && sameStat(sb, s.confStat)) return;
    s.confPath = p;
    s.confStat = sb;
    s.devices.clear();
    FILE* f = std::fopen(p, "r");
    if (!f) return;
    char buf[4096];
    int lineNo = 0;
    while (std::fgets(buf, sizeof buf, f)) {
        ++lineNo;
        std::string line(buf);
        if (const auto hash = line.find('#'); hash != std::string::npos) line.resize(hash);
        if (line.find_first_not_of(" \t\r\n") == std::string::npos) continue;
        DeviceConfig c;
        const std::string err = parseLine(line, c);
        if (!err.empty()) {
            complain(std::string(p) + ":" + std::to_string(lineNo) + ": " + err + "; line ignored");
            continue;
        }
        const std::string path = c.path;  // C++17 evaluates the right of `=` first: c is gone by then
        s.devices[path] = std::make_shared<Device>(std::move(c));
    }
    std::fclose(f);
}

void unplug(Device& d, std::int64_t now, std::int64_t replugAfterMs) {
    if (!d.plugged) return;
    d.plugged = false;
    ++d.generation;
    d.replugAtNs = replugAfterMs >= 0 ? now + replugAfterMs * 1'000'000 : -1;
}

void replug(Device& d) {
    if (d.plugged) return;
    d.plugged = true;
    d.replugAtNs = -1;
    d.resetFormat();  // a camera comes back in its power-on format
}

template <class F>
void forPath(State& s, const std::string& path, F f) {
    std::set<Device*> seen;
    if (auto it = s.devices.find(path); it != s.devices.end()) {
        seen.insert(it->second.get());
        f(*it->second);
    }
    for (auto& [fd, h] : s.handles)
        if (h->dev->cfg.path == path && seen.insert(h->dev.get()).second) f(*h->dev);
}

void applyCommand(State& s, const std::string& line) {
    std::stringstream ss(line);
    std::string cmd, path;
    long long n = 0;
    if (!(ss >> cmd)) return;
    if (!(ss >> path)) {
        complain("control: '" + line + "' needs a device path");
        return;
    }
    const bool numeric = cmd == "stall" || cmd == "drop" || cmd == "error" || cmd == "bogus";
    if (numeric && !(ss >> n)) {
        complain("control: '" + line + "' needs a number");
        return;
    }
    const std::int64_t now = nowNs();
    if (cmd == "unplug")
        forPath(s, path, [&](Device& d) { unplug(d, now, -1); });
    else if (cmd == "replug")
        forPath(s, path, [&](Device& d) { replug(d); });
    else if (cmd == "stall")
        forPath(s, path, [&](Device& d) { d.stallUntilNs = now + n * 1'000'000; });
    else if (cmd == "drop")
        forPath(s, path, [&](Device& d) { d.dropsPending += static_cast<int>(n); });
    else if (cmd == "error")
        forPath(s, path, [&](Device& d) { d.errorsPending += static_cast<int>(n); });
    else if (cmd == "bogus")
        forPath(s, path, [&](Device& d) { d.bogusPending += static_cast<int>(n); });
    else
        complain("control: unknown command '" + cmd + "'");
}

void refreshControl(State& s) {
    const char* p = std::getenv("HOTGAUGE_FAKE_V4L2_CONTROL");
    if (!p || !*p) return;
    struct stat sb {};
    if (stat(p, &sb) != 0) return;
    if (s.ctlPath == p && sameStat(sb, s.ctlStat)) return;
    FILE* f = std::fopen(p, "r");
    if (!f) return;
    std::string text;
    char buf[4096];
    std::size_t got;
    while ((got = std::fread(buf, 1, sizeof buf, f)) > 0) text.append(buf, got);
    std::fclose(f);
    // Another file under the same name (even with the same inode and size) does not begin with
    // what was applied: start over.
    if (s.ctlPath != p || text.compare(0, s.ctlApplied.size(), s.ctlApplied) != 0) {
        s.ctlPath = p;
        s.ctlApplied.clear();
    }
    s.ctlStat = sb;
    std::size_t start = s.ctlApplied.size(), nl;
    // Only whole lines: a writer may be half-way through the next one.
    while ((nl = text.find('\n', start)) != std::string::npos) {
        applyCommand(s, text.substr(start, nl - start));
        start = nl + 1;
    }
    s.ctlApplied = text.substr(0, start);
}

void tick(State& s) {
    refreshControl(s);
    const std::int64_t now = nowNs();
    auto check = [now](Device& d) {
        if (!d.plugged && d.replugAtNs >= 0 && now >= d.replugAtNs) replug(d);
    };
    for (auto& [p, d] : s.devices) check(*d);
    for (auto& [fd, h] : s.handles) check(*h->dev);
}

Handle* handleOf(State& s, int fd) {
    auto it = s.handles.find(fd);
    return it == s.handles.end() ? nullptr : it->second.get();
}

// ---- frame content ----

void listImages(Device& d) {
    if (!d.imageFiles.empty() || d.warnedImages) return;
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator(d.cfg.images, ec))
        if (e.path().extension() == ".png") d.imageFiles.push_back(e.path());
    std::sort(d.imageFiles.begin(), d.imageFiles.end());
    if (d.imageFiles.empty()) {
        complain(d.cfg.path + ": no .png frames in " + d.cfg.images + "; sending black");
        d.warnedImages = true;
    }
}

cv::Mat imageFrame(Device& d, std::int64_t n) {
    if (d.imageFiles.empty()) return {};
    const auto& file = d.imageFiles[static_cast<std::size_t>(n) % d.imageFiles.size()];
    cv::Mat img = cv::imread(file.string(), cv::IMREAD_UNCHANGED);
    if (img.empty()) {
        complain("cannot read " + file.string());
        return {};
    }
    if (img.channels() == 3) cv::cvtColor(img, img, cv::COLOR_BGR2GRAY);
    if (img.channels() == 4) cv::cvtColor(img, img, cv::COLOR_BGRA2GRAY);
    if (img.cols != static_cast<int>(d.width) || img.rows != static_cast<int>(d.height)) {
        if (!d.warnedImages)
            complain(file.string() + " is " + std::to_string(img.cols) + "x" + std::to_string(img.rows) +
                     ", the device sends " + std::to_string(d.width) + "x" + std::to_string(d.height) +
                     "; resized");
        d.warnedImages = true;
        cv::resize(img, img, cv::Size(static_cast<int>(d.width), static_cast<int>(d.height)), 0, 0,
                   cv::INTER_AREA);
    }
    const bool want16 = d.fourcc == V4L2_PIX_FMT_Y16;
    if (want16 && img.depth() == CV_8U) img.convertTo(img, CV_16U, 257.0);
    if (!want16 && img.depth() == CV_16U) img.convertTo(img, CV_8U, 1.0 / 257.0);
    return img;
}

// MJPEG as USB cameras send it: the standard Huffman tables left out (the decoder supplies them).
std::vector<std::uint8_t> withoutHuffmanTables(const std::vector<std::uint8_t>& jpeg) {
    std::vector<std::uint8_t> out(jpeg.begin(), jpeg.begin() + 2);  // SOI
    std::size_t i = 2;
    while (i + 4 <= jpeg.size() && jpeg[i] == 0xFF && jpeg[i + 1] != 0xDA) {  // segments before SOS
        const std::size_t len = (static_cast<std::size_t>(jpeg[i + 2]) << 8) | jpeg[i + 3];
        if (jpeg[i + 1] != 0xC4) out.insert(out.end(), jpeg.begin() + i, jpeg.begin() + i + 2 + len);
        i += 2 + len;
    }
    out.insert(out.end(), jpeg.begin() + i, jpeg.end());
    return out;
}

// The payload of frame n with sequence seq in the device's format, cached where it repeats: the
// pattern repeats every 256 sequence numbers, images every folder length.
const std::vector<std::uint8_t>& payload(Device& d, std::int64_t n, std::uint32_t seq) {
    const bool fromImages = !d.cfg.images.empty();
    if (fromImages) listImages(d);
    const std::uint32_t key =
        fromImages ? static_cast<std::uint32_t>(
                         d.imageFiles.empty() ? 0 : n % static_cast<std::int64_t>(d.imageFiles.size()))
                   : (seq & 0xFFu);
    if (auto it = d.cache.find(key); it != d.cache.end()) return it->second;
    static std::vector<std::uint8_t> scratch;
    std::vector<std::uint8_t> bytes;
    const int w = static_cast<int>(d.width), h = static_cast<int>(d.height);
    cv::Mat img = fromImages ? imageFrame(d, n) : cv::Mat();
    auto grey = [&](int x, int y) -> std::uint8_t {
        if (!fromImages) return pattern8(x, y, seq);
        return img.empty() ? 0 : img.at<std::uint8_t>(y, x);
    };
    if (d.fourcc == V4L2_PIX_FMT_MJPEG) {
        cv::Mat g(h, w, CV_8UC1);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) g.at<std::uint8_t>(y, x) = grey(x, y);
        if (d.cfg.jpegWidth)
            cv::resize(g, g, cv::Size(static_cast<int>(d.cfg.jpegWidth), static_cast<int>(d.cfg.jpegHeight)));
        cv::Mat bgr;
        cv::cvtColor(g, bgr, cv::COLOR_GRAY2BGR);  // a camera's MJPG is colour YCbCr
        cv::imencode(".jpg", bgr, bytes, {cv::IMWRITE_JPEG_QUALITY, 95});
        if (!d.cfg.jpegDht) bytes = withoutHuffmanTables(bytes);
    } else {
        bytes.assign(d.sizeImage, 0xEE);  // padding bytes that a stride bug would copy visibly
        for (int y = 0; y < h; ++y) {
            std::uint8_t* row = bytes.data() + static_cast<std::size_t>(d.bytesPerLine) * y;
            for (int x = 0; x < w; ++x) {
                if (d.fourcc == V4L2_PIX_FMT_GREY) {
                    row[x] = grey(x, y);
                } else if (d.fourcc == V4L2_PIX_FMT_YUYV) {
                    row[2 * x] = grey(x, y);
                    row[2 * x + 1] = patternChroma(x, y, seq);
                } else {
                    const std::uint16_t v = !fromImages   ? pattern16(x, y, seq)
                                            : img.empty() ? 0
                                                          : img.at<std::uint16_t>(y, x);
                    row[2 * x] = static_cast<std::uint8_t>(v & 0xFF);
                    row[2 * x + 1] = static_cast<std::uint8_t>(v >> 8);
                }
            }
        }
    }
    // Keep at most 512 MiB of frames; beyond that a long recording is converted frame by frame.
    if (d.cacheBytes + bytes.size() > (512u << 20)) {
        scratch = std::move(bytes);
        return scratch;
    }
    d.cacheBytes += bytes.size();
    return d.cache.emplace(key, std::move(bytes)).first->second;
}

void fill(Device& d, Handle& h, std::uint32_t index, std::int64_t n, std::uint32_t seq,
          std::int64_t stampNs) {
    Buffer& b = h.bufs[index];
    std::uint8_t* dst = h.base + h.stride * index;
    const bool faults = h.faultsOn;
    if (faults && d.cfg.corrupt.has(n)) {
        for (std::uint32_t i = 0; i < d.sizeImage; ++i) dst[i] = static_cast<std::uint8_t>(i * 7 + 3);
        b.bytesUsed = d.fourcc == V4L2_PIX_FMT_MJPEG ? 4096 : d.sizeImage;
    } else {
        const auto& p = payload(d, n, seq);
        const std::size_t len = std::min<std::size_t>(p.size(), d.sizeImage);
        std::memcpy(dst, p.data(), len);
        b.bytesUsed = static_cast<std::uint32_t>(len);
    }
    if (faults && d.cfg.shortData.has(n)) b.bytesUsed /= 2;
    b.flags = d.cfg.clockFlag;
    if ((faults && d.cfg.error.has(n)) || (d.errorsPending > 0 && d.errorsPending--))
        b.flags |= V4L2_BUF_FLAG_ERROR;
    b.sequence = seq;
    std::int64_t t = stampNs;
    if (d.cfg.clockFlag == V4L2_BUF_FLAG_TIMESTAMP_UNKNOWN) t += nowNs(CLOCK_REALTIME) - nowNs();
    if (d.cfg.clockFlag == V4L2_BUF_FLAG_TIMESTAMP_COPY) t = 0;
    b.stamp.tv_sec = t / 1'000'000'000;
    b.stamp.tv_usec = (t % 1'000'000'000) / 1000;
    b.done = true;
    b.queued = false;
}

// Produce the frames that are due while buffers are queued.
void pump(Handle& h, std::int64_t now) {
    Device& d = *h.dev;
    if (!h.streaming || h.dead()) return;
    const std::int64_t period = d.periodNs();
    while (!h.incoming.empty() && now >= h.nextDueNs) {
        const std::int64_t n = h.frameIndex;
        if (h.faultsOn && n == d.cfg.stallAt && !h.stallDone) {
            h.stallDone = true;
            h.nextDueNs += d.cfg.stallMs * 1'000'000;
            continue;
        }
        if (d.stallUntilNs > h.nextDueNs) {
            h.nextDueNs = d.stallUntilNs;
            continue;
        }
        if (h.faultsOn && n == d.cfg.unplugAt && !h.unplugDone) {
            h.unplugDone = true;
            unplug(d, now, d.cfg.replugAfterMs);
            return;
        }
        // A reader that comes late gets the next frame now, stamped now: no burst of stale frames.
        const std::int64_t stamp = now - h.nextDueNs > period ? now : h.nextDueNs;
        h.nextDueNs = stamp + period;
        ++h.frameIndex;
        const std::uint32_t seq = d.cfg.seqStart + static_cast<std::uint32_t>(n);
        if ((h.faultsOn && d.cfg.drop.has(n)) || (d.dropsPending > 0 && d.dropsPending--)) continue;
        if ((h.faultsOn && d.cfg.bogus.has(n)) || (d.bogusPending > 0 && d.bogusPending--)) ++h.bogusPending;
        const std::uint32_t index = h.incoming.front();
        h.incoming.pop_front();
        fill(d, h, index, n, seq, stamp);
        h.outgoing.push_back(index);
    }
}

// ---- ioctls ----

void freeBuffers(Handle& h) {
    if (h.base) real().munmap(h.base, h.mapped);
    if (h.memfd >= 0) real().close(h.memfd);
    h.base = nullptr;
    h.memfd = -1;
    h.mapped = h.stride = 0;
    h.bufs.clear();
    h.incoming.clear();
    h.outgoing.clear();
    h.streaming = false;
    if (h.dev->owner == &h) h.dev->owner = nullptr;
}

void describe(const Handle& h, std::uint32_t index, v4l2_buffer& b) {
    const Buffer& x = h.bufs[index];
    b.index = index;
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.bytesused = x.bytesUsed;
    b.flags = (x.flags & ~V4L2_BUF_FLAG_TIMESTAMP_MASK) | h.dev->cfg.clockFlag | V4L2_BUF_FLAG_MAPPED |
              (x.queued ? V4L2_BUF_FLAG_QUEUED : 0) | (x.done ? V4L2_BUF_FLAG_DONE : 0);
    b.field = V4L2_FIELD_NONE;
    b.timestamp = x.stamp;
    b.sequence = x.sequence;
    b.m.offset = static_cast<std::uint32_t>(h.stride * index);
    b.length = h.dev->sizeImage;
}

void negotiate(const Device& d, v4l2_pix_format& pix) {
    const DeviceConfig& c = d.cfg;
    pix.width = c.grantWidth ? c.grantWidth : std::clamp(pix.width, 16u, 8192u);
    pix.height = c.grantHeight ? c.grantHeight : std::clamp(pix.height, 16u, 8192u);
    if (c.grantFourcc)
        pix.pixelformat = c.grantFourcc;
    else if (std::find(c.formats.begin(), c.formats.end(), pix.pixelformat) == c.formats.end())
        pix.pixelformat = c.formats.front();
    pix.field = V4L2_FIELD_NONE;
    Device probe(c);  // the same arithmetic as the device itself
    probe.setFormat(pix.width, pix.height, pix.pixelformat);
    pix.bytesperline = probe.bytesPerLine;
    pix.sizeimage = probe.sizeImage;
    pix.colorspace = pix.pixelformat == V4L2_PIX_FMT_MJPEG ? V4L2_COLORSPACE_JPEG : V4L2_COLORSPACE_SRGB;
    pix.priv = 0;
    pix.flags = 0;
}

struct CtrlInfo {
    std::uint32_t id;
    const char* name;
    std::uint32_t type;
    int min, max, def;
};
constexpr CtrlInfo kCtrls[] = {
    {V4L2_CID_EXPOSURE_AUTO, "Auto Exposure", V4L2_CTRL_TYPE_MENU, 0, 3, V4L2_EXPOSURE_APERTURE_PRIORITY},
    {V4L2_CID_EXPOSURE_ABSOLUTE, "Exposure Time, Absolute", V4L2_CTRL_TYPE_INTEGER, 1, 10000, 156},
    {V4L2_CID_AUTOGAIN, "Gain, Automatic", V4L2_CTRL_TYPE_BOOLEAN, 0, 1, 1},
    {V4L2_CID_GAIN, "Gain", V4L2_CTRL_TYPE_INTEGER, 0, 255, 32},
};

const CtrlInfo* control(const Device& d, std::uint32_t id) {
    for (const CtrlInfo& c : kCtrls) {
        if (c.id != id) continue;
        const bool isExposure = id == V4L2_CID_EXPOSURE_AUTO || id == V4L2_CID_EXPOSURE_ABSOLUTE;
        return (isExposure ? d.cfg.exposure : d.cfg.gain) ? &c : nullptr;
    }
    return nullptr;
}

int* controlValue(Device& d, std::uint32_t id) {
    switch (id) {
        case V4L2_CID_EXPOSURE_AUTO:
            return &d.exposureAuto;
        case V4L2_CID_EXPOSURE_ABSOLUTE:
            return &d.exposureAbsolute;
        case V4L2_CID_AUTOGAIN:
            return &d.autoGain;
        case V4L2_CID_GAIN:
            return &d.gain;
        default:
            return nullptr;
    }
}

int fail(int e) {
    errno = e;
    return -1;
}

void copyText(std::uint8_t* dst, std::size_t n, const std::string& s) {
    std::memset(dst, 0, n);
    std::memcpy(dst, s.data(), std::min(n - 1, s.size()));
}

int doIoctl(std::unique_lock<std::recursive_mutex>& lock, Handle& h, unsigned long req, void* arg) {
    Device& d = *h.dev;
    if (h.dead()) return fail(ENODEV);
    switch (req) {
        case VIDIOC_QUERYCAP: {
            auto* cap = static_cast<v4l2_capability*>(arg);
            std::memset(cap, 0, sizeof *cap);
            copyText(cap->driver, sizeof cap->driver, "hotgauge_fake");
            copyText(cap->card, sizeof cap->card, "hotgauge fake camera " + d.cfg.path);
            copyText(cap->bus_info, sizeof cap->bus_info, "platform:hotgauge-fake");
            cap->version = (6u << 16) | (1u << 8);
            cap->device_caps = V4L2_CAP_VIDEO_CAPTURE | (d.cfg.streaming ? V4L2_CAP_STREAMING : 0);
            cap->capabilities = cap->device_caps | V4L2_CAP_DEVICE_CAPS;
            return 0;
        }
        case VIDIOC_ENUM_FMT: {
            auto* f = static_cast<v4l2_fmtdesc*>(arg);
            if (f->type != V4L2_BUF_TYPE_VIDEO_CAPTURE || f->index >= d.cfg.formats.size())
                return fail(EINVAL);
            const std::uint32_t fourcc = d.cfg.formats[f->index];
            f->pixelformat = fourcc;
            f->flags = fourcc == V4L2_PIX_FMT_MJPEG ? V4L2_FMT_FLAG_COMPRESSED : 0;
            copyText(f->description, sizeof f->description,
                     fourcc == V4L2_PIX_FMT_GREY   ? "8-bit Greyscale"
                     : fourcc == V4L2_PIX_FMT_Y16  ? "16-bit Greyscale"
                     : fourcc == V4L2_PIX_FMT_YUYV ? "YUYV 4:2:2"
                                                   : "Motion-JPEG");
            return 0;
        }
        case VIDIOC_G_FMT:
        case VIDIOC_S_FMT:
        case VIDIOC_TRY_FMT: {
            auto* f = static_cast<v4l2_format*>(arg);
            if (f->type != V4L2_BUF_TYPE_VIDEO_CAPTURE) return fail(EINVAL);
            if (req == VIDIOC_G_FMT) {
                std::memset(&f->fmt.pix, 0, sizeof f->fmt.pix);
                f->fmt.pix.width = d.width;
                f->fmt.pix.height = d.height;
                f->fmt.pix.pixelformat = d.fourcc;
            }
            negotiate(d, f->fmt.pix);
            if (req == VIDIOC_S_FMT) {
                if (d.owner && !d.owner->dead()) return fail(EBUSY);  // buffers exist: vb2_is_busy
                d.setFormat(f->fmt.pix.width, f->fmt.pix.height, f->fmt.pix.pixelformat);
            }
            return 0;
        }
        case VIDIOC_G_PARM:
        case VIDIOC_S_PARM: {
            auto* p = static_cast<v4l2_streamparm*>(arg);
            if (p->type != V4L2_BUF_TYPE_VIDEO_CAPTURE) return fail(EINVAL);
            if (req == VIDIOC_S_PARM) {
                if (!d.cfg.timeperframe) return fail(ENOTTY);
                const v4l2_fract want = p->parm.capture.timeperframe;
                if (d.cfg.grantFps > 0.0) {
                    d.timePerFrame = {1000, static_cast<std::uint32_t>(std::lround(d.cfg.grantFps * 1000.0))};
                } else if (want.numerator != 0 && want.denominator != 0) {
                    const double fps =
                        std::clamp(static_cast<double>(want.denominator) / want.numerator, 0.1, 10000.0);
                    d.timePerFrame = {1000, static_cast<std::uint32_t>(std::lround(fps * 1000.0))};
                }
            }
            std::memset(&p->parm.capture, 0, sizeof p->parm.capture);
            p->parm.capture.capability = d.cfg.timeperframe ? V4L2_CAP_TIMEPERFRAME : 0;
            p->parm.capture.timeperframe = d.timePerFrame;
            return 0;
        }
        case VIDIOC_QUERYCTRL: {
            auto* q = static_cast<v4l2_queryctrl*>(arg);
            const CtrlInfo* c = nullptr;
            if (q->id & V4L2_CTRL_FLAG_NEXT_CTRL) {
                const std::uint32_t after =
                    q->id & ~(V4L2_CTRL_FLAG_NEXT_CTRL | V4L2_CTRL_FLAG_NEXT_COMPOUND);
                for (const CtrlInfo& x : kCtrls)
                    if (x.id > after && control(d, x.id) && (!c || x.id < c->id)) c = &x;
            } else {
                c = control(d, q->id);
            }
            if (!c) return fail(EINVAL);
            std::memset(q, 0, sizeof *q);
            q->id = c->id;
            q->type = c->type;
            copyText(q->name, sizeof q->name, c->name);
            q->minimum = c->min;
            q->maximum = c->max;
            q->step = 1;
            q->default_value = c->def;
            return 0;
        }
        case VIDIOC_G_CTRL:
        case VIDIOC_S_CTRL: {
            auto* c = static_cast<v4l2_control*>(arg);
            const CtrlInfo* info = control(d, c->id);
            if (!info) return fail(EINVAL);
            if (req == VIDIOC_G_CTRL) {
                c->value = *controlValue(d, c->id);
                return 0;
            }
            if (c->value < info->min || c->value > info->max) return fail(ERANGE);
            *controlValue(d, c->id) = c->value;
            return 0;
        }
        case VIDIOC_REQBUFS: {
            auto* r = static_cast<v4l2_requestbuffers*>(arg);
            if (r->type != V4L2_BUF_TYPE_VIDEO_CAPTURE || r->memory != V4L2_MEMORY_MMAP) return fail(EINVAL);
            if (d.owner && d.owner != &h && !d.owner->dead()) return fail(EBUSY);
            if (h.streaming && r->count > 0) return fail(EBUSY);
            freeBuffers(h);
            r->capabilities = V4L2_BUF_CAP_SUPPORTS_MMAP | V4L2_BUF_CAP_SUPPORTS_ORPHANED_BUFS;
            if (r->count == 0) return 0;
            r->count = std::clamp(r->count, 2u, 32u);
            const std::size_t page = static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
            h.stride = (d.sizeImage + page - 1) / page * page;
            h.mapped = h.stride * r->count;
            h.memfd = memfd_create("hotgauge-fake-v4l2", MFD_CLOEXEC);
            if (h.memfd < 0) return -1;
            if (ftruncate(h.memfd, static_cast<off_t>(h.mapped)) != 0) {
                const int e = errno;
                freeBuffers(h);
                return fail(e);
            }
            void* p = real().mmap(nullptr, h.mapped, PROT_READ | PROT_WRITE, MAP_SHARED, h.memfd, 0);
            if (p == MAP_FAILED) {
                const int e = errno;
                h.base = nullptr;
                freeBuffers(h);
                return fail(e);
            }
            h.base = static_cast<std::uint8_t*>(p);
            h.bufs.assign(r->count, Buffer{});
            d.owner = &h;
            return 0;
        }
        case VIDIOC_QUERYBUF: {
            auto* b = static_cast<v4l2_buffer*>(arg);
            if (b->type != V4L2_BUF_TYPE_VIDEO_CAPTURE || b->index >= h.bufs.size()) return fail(EINVAL);
            describe(h, b->index, *b);
            return 0;
        }
        case VIDIOC_QBUF: {
            auto* b = static_cast<v4l2_buffer*>(arg);
            if (b->type != V4L2_BUF_TYPE_VIDEO_CAPTURE || b->memory != V4L2_MEMORY_MMAP ||
                b->index >= h.bufs.size())
                return fail(EINVAL);
            Buffer& x = h.bufs[b->index];
            if (x.queued || x.done) return fail(EINVAL);
            x.queued = true;
            h.incoming.push_back(b->index);
            if (h.streaming) h.queuedSinceStreamOn = true;
            describe(h, b->index, *b);
            return 0;
        }
        case VIDIOC_DQBUF: {
            auto* b = static_cast<v4l2_buffer*>(arg);
            if (b->type != V4L2_BUF_TYPE_VIDEO_CAPTURE || b->memory != V4L2_MEMORY_MMAP) return fail(EINVAL);
            if (!h.streaming) return fail(EINVAL);
            for (;;) {
                if (h.dead()) return fail(ENODEV);
                pump(h, nowNs());
                if (h.bogusPending > 0) {
                    --h.bogusPending;
                    std::memset(b, 0, sizeof *b);
                    b->index = static_cast<std::uint32_t>(h.bufs.size()) + 3;
                    b->type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
                    b->memory = V4L2_MEMORY_MMAP;
                    b->flags = d.cfg.clockFlag;
                    return 0;
                }
                if (!h.outgoing.empty()) {
                    const std::uint32_t index = h.outgoing.front();
                    h.outgoing.pop_front();
                    h.bufs[index].done = false;
                    describe(h, index, *b);
                    return 0;
                }
                if (h.nonblocking) return fail(EAGAIN);
                if (h.incoming.empty()) return fail(EINVAL);  // would wait forever
                const std::int64_t waitNs = std::clamp<std::int64_t>(h.nextDueNs - nowNs(), 0, 20'000'000);
                const int fd = h.fd;
                const Handle* self = &h;
                lock.unlock();
                const timespec ts{0, static_cast<long>(waitNs)};
                nanosleep(&ts, nullptr);
                lock.lock();
                tick(state());
                if (handleOf(state(), fd) != self) return fail(EBADF);  // closed by another thread meanwhile
            }
        }
        case VIDIOC_STREAMON: {
            const int* type = static_cast<const int*>(arg);
            if (*type != V4L2_BUF_TYPE_VIDEO_CAPTURE || h.bufs.empty()) return fail(EINVAL);
            if (h.streaming) return 0;
            h.streaming = true;
            h.frameIndex = 0;
            h.nextDueNs = nowNs() + d.periodNs();
            h.stallDone = h.unplugDone = false;
            h.bogusPending = 0;
            h.queuedSinceStreamOn = !h.incoming.empty();
            ++d.streamsStarted;
            h.faultsOn = !d.cfg.once || d.streamsStarted == 1;
            return 0;
        }
        case VIDIOC_STREAMOFF: {
            const int* type = static_cast<const int*>(arg);
            if (*type != V4L2_BUF_TYPE_VIDEO_CAPTURE) return fail(EINVAL);
            h.streaming = false;
            h.incoming.clear();
            h.outgoing.clear();
            for (Buffer& x : h.bufs) x.queued = x.done = false;
            return 0;
        }
        default:
            return fail(ENOTTY);
    }
}

// Revents of one fake descriptor; `wakeNs` lowered to when it may next change.
short fakeRevents(Handle& h, short events, std::int64_t now, std::int64_t& wakeNs) {
    if (h.dead()) return POLLERR | POLLHUP;
    if (!h.streaming) return POLLERR;
    pump(h, now);
    if (h.dead()) return POLLERR | POLLHUP;  // the pump may have unplugged it
    if (h.bogusPending > 0 || !h.outgoing.empty()) return static_cast<short>(events & (POLLIN | POLLRDNORM));
    if (h.incoming.empty()) {
        // Streaming with no buffer ever queued: nothing to wait for (POLLERR). Once buffers went
        // round, an empty queue is a transient underrun and poll just waits (vb2 since 3.17).
        return h.queuedSinceStreamOn ? 0 : POLLERR;
    }
    wakeNs = std::min(wakeNs, std::max(h.nextDueNs, h.dev->stallUntilNs));
    return 0;
}

int fakePoll(pollfd* fds, nfds_t nfds, int timeoutMs) {
    State& s = state();
    const std::int64_t deadline =
        timeoutMs < 0 ? INT64_MAX : nowNs() + static_cast<std::int64_t>(timeoutMs) * 1'000'000;
    thread_local std::vector<pollfd> realFds;
    thread_local std::vector<nfds_t> realIndex;
    for (;;) {
        int ready = 0;
        std::int64_t wake = deadline;
        realFds.clear();
        realIndex.clear();
        {
            std::lock_guard lock(s.mu);
            tick(s);
            const std::int64_t now = nowNs();
            for (nfds_t i = 0; i < nfds; ++i) {
                if (Handle* h = handleOf(s, fds[i].fd)) {
                    fds[i].revents = fakeRevents(*h, fds[i].events, now, wake);
                    if (fds[i].revents) ++ready;
                } else {
                    realFds.push_back(fds[i]);
                    realIndex.push_back(i);
                }
            }
        }
        const std::int64_t now = nowNs();
        // Sleep in slices so a command in the control file is seen within 20 ms.
        const std::int64_t waitNs =
            ready > 0 ? 0 : std::clamp<std::int64_t>(std::min(wake, deadline) - now, 0, 20'000'000);
        const int r =
            real().poll(realFds.data(), realFds.size(), static_cast<int>((waitNs + 999'999) / 1'000'000));
        if (r < 0) return r;
        for (std::size_t k = 0; k < realFds.size(); ++k) fds[realIndex[k]].revents = realFds[k].revents;
        ready += r;
        if (ready > 0 || nowNs() >= deadline) return ready;
    }
}

bool needsMode(int flags) { return (flags & O_CREAT) || (flags & O_TMPFILE) == O_TMPFILE; }

// true when `path` is a fake device; then `result` is the fd or -1 with errno.
bool fakeOpen(const char* path, int flags, int& result) {
    if (!path || !std::getenv("HOTGAUGE_FAKE_V4L2")) return false;
    State& s = state();
    std::lock_guard lock(s.mu);
    refreshConfig(s);
    auto it = s.devices.find(path);
    trace("open %s: %s (%zu devices configured)", path, it == s.devices.end() ? "not fake" : "fake",
          s.devices.size());
    if (it == s.devices.end()) return false;
    tick(s);
    Device& d = *it->second;
    if (!d.plugged) {
        result = fail(ENOENT);
        return true;
    }
    // A real descriptor keeps fd numbers unique and is what close() finally releases.
    const int fd = real().open("/dev/null", O_RDWR | (flags & O_CLOEXEC));
    if (fd < 0) {
        result = -1;
        return true;
    }
    auto h = std::make_unique<Handle>();
    h->fd = fd;
    h->dev = it->second;
    h->generation = d.generation;
    h->nonblocking = (flags & O_NONBLOCK) != 0;
    s.handles[fd] = std::move(h);
    gHandles.fetch_add(1);
    result = fd;
    return true;
}

// A real open returned an fd number the shim still thought fake: it was closed behind our back.
int forgetStale(int fd) {
    if (fd >= 0 && gHandles.load() > 0) {
        State& s = state();
        std::lock_guard lock(s.mu);
        if (auto it = s.handles.find(fd); it != s.handles.end()) {
            freeBuffers(*it->second);
            s.handles.erase(it);
            gHandles.fetch_sub(1);
        }
    }
    return fd;
}

int openCommon(OpenFn fn, const char* path, int flags, mode_t mode) {
    int r;
    if (fakeOpen(path, flags, r)) return r;
    return forgetStale(fn(path, flags, mode));
}

int openatCommon(OpenatFn fn, int dirfd, const char* path, int flags, mode_t mode) {
    int r;
    if (path && path[0] == '/' && fakeOpen(path, flags, r)) return r;
    return forgetStale(fn(dirfd, path, flags, mode));
}

void* mmapCommon(MmapFn fn, void* addr, size_t len, int prot, int flags, int fd, off_t off) {
    if (fd >= 0 && gHandles.load() > 0) {
        State& s = state();
        std::lock_guard lock(s.mu);
        if (Handle* h = handleOf(s, fd)) {
            if (h->dead()) return (errno = ENODEV, MAP_FAILED);
            if (h->bufs.empty() || !(flags & MAP_SHARED) || off < 0 || h->stride == 0 ||
                static_cast<std::size_t>(off) % h->stride != 0 ||
                static_cast<std::size_t>(off) / h->stride >= h->bufs.size() || len > h->stride)
                return (errno = EINVAL, MAP_FAILED);
            void* p = real().mmap(addr, len, prot, flags, h->memfd, off);
            if (p != MAP_FAILED) {
                s.mappings[reinterpret_cast<std::uintptr_t>(p)] = len;
                gMappings.fetch_add(1);
            }
            return p;
        }
    }
    return fn(addr, len, prot, flags, fd, off);
}

}  // namespace

// ---- the intercepted entry points ----

extern "C" {

// Lets a test tell that the shim is loaded.
__attribute__((visibility("default"))) int hotgauge_fake_v4l2_loaded() { return 1; }

int open(const char* path, int flags, ...) {
    mode_t mode = 0;
    if (needsMode(flags)) {
        va_list ap;
        va_start(ap, flags);
        mode = static_cast<mode_t>(va_arg(ap, int));
        va_end(ap);
    }
    return openCommon(real().open, path, flags, mode);
}

int open64(const char* path, int flags, ...) {
    mode_t mode = 0;
    if (needsMode(flags)) {
        va_list ap;
        va_start(ap, flags);
        mode = static_cast<mode_t>(va_arg(ap, int));
        va_end(ap);
    }
    return openCommon(real().open64, path, flags, mode);
}

int __open_2(const char* path, int flags) { return openCommon(real().open, path, flags, 0); }
int __open64_2(const char* path, int flags) { return openCommon(real().open64, path, flags, 0); }

int openat(int dirfd, const char* path, int flags, ...) {
    mode_t mode = 0;
    if (needsMode(flags)) {
        va_list ap;
        va_start(ap, flags);
        mode = static_cast<mode_t>(va_arg(ap, int));
        va_end(ap);
    }
    return openatCommon(real().openat, dirfd, path, flags, mode);
}

int openat64(int dirfd, const char* path, int flags, ...) {
    mode_t mode = 0;
    if (needsMode(flags)) {
        va_list ap;
        va_start(ap, flags);
        mode = static_cast<mode_t>(va_arg(ap, int));
        va_end(ap);
    }
    return openatCommon(real().openat64, dirfd, path, flags, mode);
}

int __openat_2(int dirfd, const char* path, int flags) {
    return openatCommon(real().openat, dirfd, path, flags, 0);
}
int __openat64_2(int dirfd, const char* path, int flags) {
    return openatCommon(real().openat64, dirfd, path, flags, 0);
}

int close(int fd) {
    if (fd >= 0 && gHandles.load() > 0) {
        State& s = state();
        std::lock_guard lock(s.mu);
        if (auto it = s.handles.find(fd); it != s.handles.end()) {
            // Also a dead file whose device a newer one took over still holds its own buffers.
            freeBuffers(*it->second);
            s.handles.erase(it);
            gHandles.fetch_sub(1);
        }
    }
    return real().close(fd);
}

int ioctl(int fd, unsigned long request, ...) noexcept {
    va_list ap;
    va_start(ap, request);
    void* arg = va_arg(ap, void*);
    va_end(ap);
    if (fd >= 0 && gHandles.load() > 0) {
        State& s = state();
        std::unique_lock lock(s.mu);
        if (Handle* h = handleOf(s, fd)) {
            tick(s);
            if (!arg) return fail(EFAULT);
            try {
                return doIoctl(lock, *h, request, arg);
            } catch (const std::exception& e) {  // OpenCV or allocation, painting a frame
                complain(std::string("ioctl: ") + e.what());
                return fail(EIO);
            }
        }
    }
    return real().ioctl(fd, request, arg);
}

void* mmap(void* addr, size_t len, int prot, int flags, int fd, off_t off) noexcept {
    return mmapCommon(real().mmap, addr, len, prot, flags, fd, off);
}

void* mmap64(void* addr, size_t len, int prot, int flags, int fd, off_t off) noexcept {
    return mmapCommon(real().mmap64, addr, len, prot, flags, fd, off);
}

int munmap(void* addr, size_t len) noexcept {
    if (gMappings.load() > 0) {
        State& s = state();
        std::lock_guard lock(s.mu);
        if (s.mappings.erase(reinterpret_cast<std::uintptr_t>(addr)) > 0) gMappings.fetch_sub(1);
    }
    return real().munmap(addr, len);
}

int poll(pollfd* fds, nfds_t nfds, int timeout) {
    if (gHandles.load() > 0 && fds) {
        State& s = state();
        bool anyFake = false;
        {
            std::lock_guard lock(s.mu);
            for (nfds_t i = 0; i < nfds && !anyFake; ++i) anyFake = handleOf(s, fds[i].fd) != nullptr;
        }
        if (anyFake) {
            try {
                return fakePoll(fds, nfds, timeout);
            } catch (const std::exception& e) {
                complain(std::string("poll: ") + e.what());
                return fail(EIO);
            }
        }
    }
    return real().poll(fds, nfds, timeout);
}

int __poll_chk(pollfd* fds, nfds_t nfds, int timeout, size_t /*fdslen*/) { return poll(fds, nfds, timeout); }

}  // extern "C"
