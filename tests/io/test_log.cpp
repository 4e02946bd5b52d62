// The log's line format: to a terminal or file with its own timestamp; to the journal (stderr is the
// stream $JOURNAL_STREAM names) with the syslog priority prefix and no timestamp (io/log.h).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>

#include "io/log.h"
#include "tests/support/child_process.h"
#include "tests/support/files.h"

namespace hotgauge::io {
namespace {

// Logs three lines in a child process whose stderr is `path`, with JOURNAL_STREAM naming `stream`
// ("" = unset; "self" = the dev:inode of `path` itself, as systemd sets it). The decision is made
// once per process, so each case needs a fresh one.
std::string logInChild(const std::string& path, const std::string& stream) {
    const int code = testsupport::inChild([&] {
        const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (fd < 0 || ::dup2(fd, 2) < 0) return 3;
        struct stat st {};
        ::fstat(fd, &st);
        if (stream == "self") {
            const std::string v = std::to_string(st.st_dev) + ":" + std::to_string(st.st_ino);
            ::setenv("JOURNAL_STREAM", v.c_str(), 1);
        } else if (!stream.empty()) {
            ::setenv("JOURNAL_STREAM", stream.c_str(), 1);
        } else {
            ::unsetenv("JOURNAL_STREAM");
        }
        const auto log = moduleLogger("probe");
        log->info("one");
        log->warn("two");
        log->error("three");
        std::fprintf(stderr, "%swritten straight\n", errorLinePrefix());
        std::fflush(stderr);
        return 0;
    });
    EXPECT_EQ(code, 0);
    return testsupport::readText(path);
}

const std::string kPath = ::testing::TempDir() + "hotgauge_log_" + std::to_string(::getpid()) + ".txt";

TEST(Log, ToTheJournalEachLineCarriesItsPriorityAndNoTimestamp) {
    EXPECT_EQ(logInChild(kPath, "self"),
              "<6>info  [probe] one\n"
              "<4>warning [probe] two\n"
              "<3>error [probe] three\n"
              "<3>written straight\n");
    std::filesystem::remove(kPath);
}

TEST(Log, ToAFileOrAnotherStreamEachLineCarriesItsTime) {
    // Unset, another stream's dev:inode (stderr redirected away from the journal), and garbage.
    // "YYYY-MM-DD HH:MM:SS.mmm " and the rest (checked by hand: std::regex trips GCC 12's
    // -Wmaybe-uninitialized under the sanitizers).
    const auto timed = [](const std::string& l, const std::string& rest) {
        const std::string shape = "dddd-dd-dd dd:dd:dd.ddd ";
        if (l.size() != shape.size() + rest.size() || l.substr(shape.size()) != rest) return false;
        for (size_t i = 0; i < shape.size(); ++i)
            if (shape[i] == 'd' ? !std::isdigit(static_cast<unsigned char>(l[i])) : l[i] != shape[i])
                return false;
        return true;
    };
    const std::string want[] = {"info  [probe] one", "warning [probe] two", "error [probe] three"};
    for (const std::string stream : {"", "1:2", "not a stream"}) {
        SCOPED_TRACE("JOURNAL_STREAM=" + stream);
        std::istringstream text(logInChild(kPath, stream));
        std::string l;
        int lines = 0;
        while (std::getline(text, l)) {
            if (lines < 3)
                EXPECT_TRUE(timed(l, want[lines])) << l;
            else
                EXPECT_EQ(l, "written straight");
            ++lines;
        }
        EXPECT_EQ(lines, 4);
    }
    std::filesystem::remove(kPath);
}

// A repeated cause: `burst` lines per period pass, the rest are counted and their number goes with
// the next line let through.
TEST(Log, LimiterPassesABurstPerPeriodAndCountsTheRest) {
    LogLimiter limiter(3, 1000);
    std::int64_t held = -1;
    int passed = 0;
    for (int i = 0; i < 100; ++i) {
        if (limiter.allow(5000 + i, held)) {
            ++passed;
            EXPECT_EQ(held, 0);
        }
    }
    EXPECT_EQ(passed, 3);
    EXPECT_FALSE(limiter.allow(5999, held));  // still the same period
    ASSERT_TRUE(limiter.allow(6000, held));
    EXPECT_EQ(held, 98);
    EXPECT_EQ(LogLimiter::heldBackText(held), " (98 more like this held back)");
    ASSERT_TRUE(limiter.allow(6001, held));
    EXPECT_EQ(held, 0);
    EXPECT_EQ(LogLimiter::heldBackText(0), "");
}

// Every module logs through moduleLogger (one sink, one format, the journal's priorities): none
// makes a spdlog logger of its own or writes through spdlog's default logger, whose lines go to
// stdout in spdlog's format and miss the journal's priority. A scan of the sources, since a
// logger built elsewhere would only show once its module runs under systemd.
TEST(Log, NoModuleBuildsItsOwnSpdlogLogger) {
    namespace fs = std::filesystem;
    const std::string root = HOTGAUGE_SOURCE_DIR;
    static const char* const kForbidden[] = {
        "spdlog::default_logger",
        "spdlog::set_default_logger",
        "spdlog::register_logger",
        "spdlog::initialize_logger",
        "spdlog::get(",
        "make_shared<spdlog::logger>",
        "_color_mt",
        "_color_st",
        "spdlog::stdout_logger",
        "spdlog::stderr_logger",
        "spdlog::basic_logger",
        "spdlog::rotating_logger",
        "spdlog::set_pattern",
        "spdlog::set_level",
        "spdlog::trace(",
        "spdlog::debug(",
        "spdlog::info(",
        "spdlog::warn(",
        "spdlog::error(",
        "spdlog::critical(",
        "spdlog::log(",
    };
    int scanned = 0;
    std::string found;
    for (const char* module : {"core", "config", "io", "pipeline", "daemon", "tools"}) {
        for (const auto& e : fs::recursive_directory_iterator(root + "/" + module)) {
            const std::string ext = e.path().extension().string();
            if (!e.is_regular_file() || (ext != ".cpp" && ext != ".h")) continue;
            const std::string rel = fs::relative(e.path(), root).string();
            if (rel == "io/log.cpp") continue;  // the one place loggers are made
            ++scanned;
            std::istringstream text(testsupport::readText(e.path().string()));
            int lineNo = 0;
            for (std::string line; std::getline(text, line);) {
                ++lineNo;
                for (const char* f : kForbidden)
                    if (line.find(f) != std::string::npos)
                        found += rel + ":" + std::to_string(lineNo) + ": " + f + " (use io::moduleLogger)\n";
            }
        }
    }
    EXPECT_GT(scanned, 50) << "the source tree was not found under " << root;
    EXPECT_EQ(found, "");
}

}  // namespace
}  // namespace hotgauge::io
