// Test side of the fake V4L2 device: per-process config and control files, and what to count.
#pragma once

#include <dlfcn.h>
#include <spdlog/sinks/ringbuffer_sink.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "io/log.h"
#include "tests/support/files.h"

namespace hotgauge::testing {

namespace fs = std::filesystem;

[[nodiscard]] inline bool fakeV4l2Loaded() {
    return dlsym(RTLD_DEFAULT, "hotgauge_fake_v4l2_loaded") != nullptr;
}

// One folder per process: ctest runs the cases in parallel, each in its own process.
class FakeCamera {
  public:
    // Fresh file names for every instance: the shim tells files apart by name first.
    FakeCamera()
        : dir_(testsupport::freshTempDir("fakev4l2")),
          control_(dir_ / ("control" + std::to_string(++instances()))) {
        ::setenv("HOTGAUGE_FAKE_V4L2_CONTROL", control_.c_str(), 1);
    }
    ~FakeCamera() {
        ::unsetenv("HOTGAUGE_FAKE_V4L2");
        ::unsetenv("HOTGAUGE_FAKE_V4L2_CONTROL");
        std::error_code ec;
        fs::remove_all(dir_, ec);
    }
    FakeCamera(const FakeCamera&) = delete;
    FakeCamera& operator=(const FakeCamera&) = delete;

    // A new file each time, so the shim sees a change even within one timestamp tick.
    void configure(const std::string& lines) {
        const fs::path p = dir_ / ("fake" + std::to_string(++instances()) + ".conf");
        std::ofstream(p) << lines << "\n";
        ::setenv("HOTGAUGE_FAKE_V4L2", p.c_str(), 1);
    }
    void command(const std::string& line) { std::ofstream(control(), std::ios::app) << line << "\n"; }
    [[nodiscard]] std::string control() const { return control_.string(); }
    [[nodiscard]] const fs::path& dir() const { return dir_; }

  private:
    static int& instances() {
        static int n = 0;
        return n;
    }
    fs::path dir_;
    fs::path control_;
};

[[nodiscard]] inline int openFdCount() {
    int n = 0;
    for (const auto& e : fs::directory_iterator("/proc/self/fd")) (void)e, ++n;
    return n;
}

// Lines of /proc/self/maps, all or those containing `needle`.
[[nodiscard]] inline int mapsLines(const std::string& needle = "") {
    std::ifstream in("/proc/self/maps");
    int n = 0;
    for (std::string line; std::getline(in, line);)
        if (needle.empty() || line.find(needle) != std::string::npos) ++n;
    return n;
}

// Collects what the "v4l2" logger (the project's, io/log.h) says while it lives.
class LogCapture {
  public:
    LogCapture()
        : sink_(std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(256)), logger_(io::moduleLogger("v4l2")) {
        logger_->sinks().push_back(sink_);
        logger_->set_level(spdlog::level::debug);
    }
    ~LogCapture() {
        auto& sinks = logger_->sinks();
        sinks.erase(std::remove(sinks.begin(), sinks.end(), sink_), sinks.end());
    }
    LogCapture(const LogCapture&) = delete;
    LogCapture& operator=(const LogCapture&) = delete;

    [[nodiscard]] std::vector<std::string> lines() const { return sink_->last_formatted(); }
    [[nodiscard]] int count(const std::string& needle) const {
        int n = 0;
        for (const auto& l : lines()) n += l.find(needle) != std::string::npos;
        return n;
    }

  private:
    std::shared_ptr<spdlog::sinks::ringbuffer_sink_mt> sink_;
    std::shared_ptr<spdlog::logger> logger_;
};

}  // namespace hotgauge::testing
