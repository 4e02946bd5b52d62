// Module loggers sharing one stderr sink and one level.
#include "io/log.h"

#include <spdlog/pattern_formatter.h>
#include <spdlog/sinks/stdout_sinks.h>
#include <sys/stat.h>

#include <cstdio>
#include <cstdlib>
#include <mutex>

namespace hotgauge::io {
namespace {

std::mutex& registryMutex() {
    static std::mutex m;
    return m;
}

spdlog::level::level_enum& currentLevel() {
    static spdlog::level::level_enum level = spdlog::level::info;
    return level;
}

std::shared_ptr<spdlog::sinks::stderr_sink_mt> sharedSink() {
    static auto sink = std::make_shared<spdlog::sinks::stderr_sink_mt>();
    return sink;
}

// "%*": the line's syslog priority as sd-daemon(3) prefixes it (trace and debug 7, info 6, warn 4,
// error 3, critical 2).
class PriorityFlag final : public spdlog::custom_flag_formatter {
  public:
    void format(const spdlog::details::log_msg& msg, const std::tm&, spdlog::memory_buf_t& dest) override {
        static constexpr const char* kPrefix[] = {"<7>", "<7>", "<6>", "<4>", "<3>", "<2>", "<6>"};
        const auto l = static_cast<size_t>(msg.level);
        const char* p = kPrefix[l < std::size(kPrefix) ? l : 2];
        dest.append(p, p + 3);
    }
    [[nodiscard]] std::unique_ptr<custom_flag_formatter> clone() const override {
        return std::make_unique<PriorityFlag>();
    }
};

}  // namespace

bool stderrIsTheJournal() {
    static const bool journal = [] {
        const char* stream = std::getenv("JOURNAL_STREAM");
        unsigned long long dev = 0, ino = 0;
        struct stat st {};
        return stream && std::sscanf(stream, "%llu:%llu", &dev, &ino) == 2 && ::fstat(2, &st) == 0 &&
               static_cast<unsigned long long>(st.st_dev) == dev &&
               static_cast<unsigned long long>(st.st_ino) == ino;
    }();
    return journal;
}

const char* errorLinePrefix() { return stderrIsTheJournal() ? "<3>" : ""; }

std::shared_ptr<spdlog::logger> moduleLogger(const std::string& module) {
    std::lock_guard<std::mutex> lock(registryMutex());
    if (auto existing = spdlog::get(module)) return existing;
    auto logger = std::make_shared<spdlog::logger>(module, sharedSink());
    // Time, level and module: "2026-12-15 02:30:01.123 info  [pipeline] ..."; to the journal its
    // priority instead of the time (log.h).
    auto formatter = std::make_unique<spdlog::pattern_formatter>();
    if (stderrIsTheJournal())
        formatter->add_flag<PriorityFlag>('*').set_pattern("%*%-5l [%n] %v");
    else
        formatter->set_pattern("%Y-%m-%d %H:%M:%S.%e %-5l [%n] %v");
    logger->set_formatter(std::move(formatter));
    logger->set_level(currentLevel());
    logger->flush_on(spdlog::level::info);
    spdlog::register_logger(logger);
    return logger;
}

bool setLogLevel(const std::string& level) {
    const spdlog::level::level_enum l = spdlog::level::from_str(level);
    // from_str gives `off` for anything it does not know.
    if (l == spdlog::level::off && level != "off") return false;
    std::lock_guard<std::mutex> lock(registryMutex());
    currentLevel() = l;
    spdlog::apply_all([l](const std::shared_ptr<spdlog::logger>& lg) { lg->set_level(l); });
    return true;
}

bool LogLimiter::allow(std::int64_t nowMs, std::int64_t& heldBack) {
    heldBack = 0;
    if (!started_ || nowMs - windowStartMs_ >= periodMs_) {
        started_ = true;
        windowStartMs_ = nowMs;
        inWindow_ = 0;
    }
    if (inWindow_ >= burst_) {
        ++heldBack_;
        return false;
    }
    ++inWindow_;
    heldBack = heldBack_;
    heldBack_ = 0;
    return true;
}

std::string LogLimiter::heldBackText(std::int64_t heldBack) {
    return heldBack > 0 ? " (" + std::to_string(heldBack) + " more like this held back)" : std::string();
}

}  // namespace hotgauge::io
