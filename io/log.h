// Named loggers, one per module ("pipeline", "capture", "v4l2", "modbus", ...), all writing to
// stderr (journald keeps it under systemd) with one level for all.
//
// Lines are "YYYY-MM-DD HH:MM:SS.mmm level [module] message" on a terminal or file. When stderr is
// the journal's stream (systemd.exec(5), $JOURNAL_STREAM: "dev:inode" of the stream, to compare
// with fstat of stderr), the timestamp is left to journald and each line starts with its syslog
// priority instead, "<6>info  [module] message" (sd-daemon(3)'s "<N>" prefixes, read by journald
// with the default SyslogLevelPrefix=yes), so `journalctl -p warning` finds the warnings.
#pragma once

#include <spdlog/spdlog.h>

#include <cstdint>
#include <memory>
#include <string>

namespace hotgauge::io {

// The logger of a module, made on first use. Thread-safe.
[[nodiscard]] std::shared_ptr<spdlog::logger> moduleLogger(const std::string& module);
// Applies to every module logger, existing and future. False for an unknown level name.
[[nodiscard]] bool setLogLevel(const std::string& level);
// True when stderr is the journal's stream (decided once, at the first call).
[[nodiscard]] bool stderrIsTheJournal();
// What a line written straight to stderr at error priority starts with: "<3>" to the journal, else "".
[[nodiscard]] const char* errorLinePrefix();

// Holds back a cause that repeats: at most `burst` lines per `periodMs` pass, the rest are counted
// and the count goes with the next line let through ("... (N more like this in the last S s)"), so
// a storm writes a few lines a second at most and loses no count. One per cause (a peer
// connecting, a malformed frame, ...). Thread-bound to its caller.
class LogLimiter {
  public:
    LogLimiter(int burst, std::int64_t periodMs) : burst_(burst), periodMs_(periodMs) {}
    // True when a line may be written at `nowMs` (a monotonic clock); `heldBack` then says how many
    // were held back since the last one written (0 otherwise).
    [[nodiscard]] bool allow(std::int64_t nowMs, std::int64_t& heldBack);
    // " (N more like this held back)" for `heldBack` > 0, else "".
    [[nodiscard]] static std::string heldBackText(std::int64_t heldBack);

  private:
    int burst_;
    std::int64_t periodMs_;
    std::int64_t windowStartMs_ = 0;
    int inWindow_ = 0;
    bool started_ = false;
    std::int64_t heldBack_ = 0;
};

}  // namespace hotgauge::io
