// Progress of long work on stderr: one updating line on a terminal, a line every 10 % in logs.
#pragma once

#include <unistd.h>

#include <cstdio>
#include <string>

namespace hotgauge::tools {

class Progress {
  public:
    explicit Progress(std::string prefix) : prefix_(std::move(prefix)) {}

    // `suffix` (e.g. "12 valid") is appended when not empty.
    void show(const char* what, long long done, long long total, const std::string& suffix = "") {
        const int percent = total > 0 ? static_cast<int>(done * 100 / total) : 100;
        if (!tty_ && percent / 10 == lastPercent_ / 10 && done != total) return;
        lastPercent_ = percent;
        std::fprintf(stderr, tty_ ? "\r%s: %s %lld/%lld%s%s" : "%s: %s %lld/%lld%s%s\n", prefix_.c_str(),
                     what, done, total, suffix.empty() ? "" : ", ", suffix.c_str());
        if (tty_ && done == total) std::fprintf(stderr, "\n");
        std::fflush(stderr);
    }

  private:
    std::string prefix_;
    bool tty_ = isatty(STDERR_FILENO) != 0;
    int lastPercent_ = -1;
};

}  // namespace hotgauge::tools
