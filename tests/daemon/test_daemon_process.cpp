// The real hotgauged started the ways a shell or a careless supervisor starts it: its stderr a pipe
// the reader closes (`hotgauged ... | head`), its fds 1 and 2 closed; it keeps serving Modbus.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <thread>
#include <tuple>
#include <utility>
#include <vector>

#include "common/exit_codes.h"
#include "tests/support/child_process.h"
#include "tests/support/daemon_run.h"
#include "tests/support/loopback.h"
#include "tests/support/station.h"
#include "tests/support/tool_run.h"

namespace hotgauge {
namespace {

namespace fs = std::filesystem;
using testsupport::readText;

// Everything a client receives after asking for holding registers 0..9 (unit 1), until the server
// has been quiet for `quietMs` (bounded by 5 s): exactly the 29-byte answer when nothing else
// reaches the socket.
std::string readRegistersRaw(int port, int quietMs = 300) {
    const int fd = testsupport::connectLoopback(port);
    if (fd < 0) return "(no connection)";
    const std::uint8_t req[] = {0x12, 0x34, 0, 0, 0, 6, 1, 3, 0, 0, 0, 10};
    std::string got;
    if (::send(fd, req, sizeof req, MSG_NOSIGNAL) == static_cast<ssize_t>(sizeof req)) {
        const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(5);
        while (std::chrono::steady_clock::now() < end) {
            pollfd p{fd, POLLIN, 0};
            if (::poll(&p, 1, got.size() >= 29 ? quietMs : 1000) <= 0) {
                if (got.size() >= 29) break;
                continue;
            }
            char buf[4096];
            const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
            if (n <= 0) break;
            got.append(buf, static_cast<size_t>(n));
        }
    }
    ::close(fd);
    return got;
}

// The answer to readRegistersRaw's request: transaction 0x1234, unit 1, function 3, 20 bytes.
bool isTheRegistersAnswer(const std::string& r) {
    return r.size() == 29 && static_cast<std::uint8_t>(r[0]) == 0x12 &&
           static_cast<std::uint8_t>(r[1]) == 0x34 && r[5] == 23 && r[6] == 1 && r[7] == 3 && r[8] == 20;
}

using testsupport::DaemonChild;

class DaemonProcess : public ::testing::Test {
  protected:
    void SetUp() override {
        dir_ = testsupport::freshTempDir("daemon_process");
        ASSERT_TRUE(testsupport::copyReplayFromStation(dir_));
        testsupport::writeDaemonConfig(dir_ + "/hg.yaml", dir_);
        port_ = testsupport::freeLoopbackPort();
    }
    void TearDown() override { fs::remove_all(dir_); }
    // A looping replay at its recorded pace (live-like), connections logged (debug).
    [[nodiscard]] std::vector<std::string> args() const {
        std::vector<std::string> a = testsupport::replayDaemonArgs(dir_, port_, dir_ + "/hg.yaml");
        a.insert(a.end(), {"--log-level", "debug"});
        return a;
    }
    bool waitForPort(DaemonChild& d) {
        for (int i = 0; i < 1200 && d.poll() == DaemonChild::kRunning; ++i) {
            if (const int fd = testsupport::connectLoopback(port_); fd >= 0) return ::close(fd), true;
            std::this_thread::sleep_for(std::chrono::milliseconds(100));
        }
        return false;
    }
    std::string dir_;
    int port_ = 0;
};

TEST_F(DaemonProcess, KeepsServingWhenItsStderrPipeIsClosed) {
    int pipeFds[2];
    ASSERT_EQ(::pipe2(pipeFds, O_CLOEXEC), 0);
    DaemonChild d(args(), [&](posix_spawn_file_actions_t& fa) {
        posix_spawn_file_actions_adddup2(&fa, pipeFds[1], 2);
        posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
    });
    ::close(pipeFds[1]);
    // Read its log until it is ready, as `| head` would, then close the pipe.
    std::string log;
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    while (log.find("] ready") == std::string::npos && std::chrono::steady_clock::now() < end) {
        pollfd p{pipeFds[0], POLLIN, 0};
        if (::poll(&p, 1, 1000) <= 0) continue;
        char buf[4096];
        const ssize_t n = ::read(pipeFds[0], buf, sizeof buf);
        if (n <= 0) break;
        log.append(buf, static_cast<size_t>(n));
    }
    ::close(pipeFds[0]);
    ASSERT_NE(log.find("] ready"), std::string::npos) << log;
    // Every connection is a debug line written into the closed pipe (EPIPE; SIGPIPE would kill it).
    for (int i = 0; i < 5; ++i) {
        EXPECT_TRUE(isTheRegistersAnswer(readRegistersRaw(port_, 50))) << "request " << i;
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    EXPECT_EQ(d.poll(), DaemonChild::kRunning) << "hotgauged died (1013 = SIGPIPE)";
    EXPECT_EQ(d.terminate(), 0);
}

TEST_F(DaemonProcess, ClosedStdoutAndStderrAreNotTakenBySocketsOrFiles) {
    DaemonChild d(args(), [](posix_spawn_file_actions_t& fa) {
        posix_spawn_file_actions_addclose(&fa, 1);
        posix_spawn_file_actions_addclose(&fa, 2);
    });
    ASSERT_TRUE(waitForPort(d)) << "exit " << d.poll();
    // Its fds 1 and 2 are /dev/null, so nothing it opens (listening socket, clients, files) is there.
    for (int fd : {1, 2}) {
        std::error_code ec;
        const fs::path target =
            fs::read_symlink("/proc/" + std::to_string(d.pid()) + "/fd/" + std::to_string(fd), ec);
        EXPECT_EQ(target, "/dev/null") << "fd " << fd << (ec ? ": " + ec.message() : "");
    }
    // Each connection logs a line: none of it reaches a client, which gets its answer and nothing else.
    for (int i = 0; i < 5; ++i) {
        const std::string r = readRegistersRaw(port_);
        EXPECT_TRUE(isTheRegistersAnswer(r)) << "request " << i << ": " << r.size() << " bytes: " << r;
    }
    EXPECT_EQ(d.poll(), DaemonChild::kRunning);
    EXPECT_EQ(d.terminate(), 0);
}

// The exit codes of common/exit_codes.h at start: what systemd must not retry (65, 78) apart from
// what may come (66: an input named on the command line), and --help and --version.
TEST_F(DaemonProcess, StartFailuresExitWithTheCodeOfTheirCause) {
    const auto run = [&](const std::vector<std::string>& a, const std::string& name) {
        const std::string err = dir_ + "/" + name + ".err";
        DaemonChild d(a, DaemonChild::streamsTo(dir_ + "/" + name + ".out", err));
        const int code = d.wait(120);
        d.kill();  // before reading what it wrote, had it not ended
        return std::make_pair(code, readText(err));
    };
    const std::string text = readText(dir_ + "/cal.yaml");
    std::ofstream(dir_ + "/cut.yaml") << text.substr(0, text.size() / 2);
    const std::string replay = dir_ + "/recording", port = "127.0.0.1:" + std::to_string(port_);
    // A corrupt calibration: 65, the file named.
    auto [code, err] =
        run({"--calibration", dir_ + "/cut.yaml", "--replay", replay, "--modbus-bind", port}, "cut");
    EXPECT_EQ(code, 65) << err;
    EXPECT_NE(err.find("cut.yaml"), std::string::npos) << err;
    // The config names a calibration that is not there: 78 (a restart will not bring it).
    std::ofstream(dir_ + "/nocal.yaml")
        << "version: 1\nstation: {calibration_file: " << dir_ << "/gone.yaml}\n";
    std::tie(code, err) =
        run({"--config", dir_ + "/nocal.yaml", "--replay", replay, "--modbus-bind", port}, "nocal");
    EXPECT_EQ(code, 78) << err;
    EXPECT_NE(err.find("gone.yaml: no such calibration file (station.calibration_file)"), std::string::npos)
        << err;
    // Named on the command line and not there: 66.
    std::tie(code, err) =
        run({"--calibration", dir_ + "/gone.yaml", "--replay", replay, "--modbus-bind", port}, "gone");
    EXPECT_EQ(code, 66) << err;
    // The config names a recording folder that is not there: 78; one that is no recording: 65.
    std::ofstream(dir_ + "/norec.yaml")
        << "version: 1\nsource: {camera_mode: replay, replay_dir: " << dir_ << "/nowhere}\n";
    std::tie(code, err) =
        run({"--config", dir_ + "/norec.yaml", "--calibration", dir_ + "/cal.yaml", "--modbus-bind", port},
            "norec");
    EXPECT_EQ(code, 78) << err;
    fs::create_directories(dir_ + "/empty");
    std::tie(code, err) = run(
        {"--calibration", dir_ + "/cal.yaml", "--replay", dir_ + "/empty", "--modbus-bind", port}, "empty");
    EXPECT_EQ(code, 65) << err;
    // --help prints the one table (73 included), --version the version.
    std::tie(code, err) = run({"--help"}, "help");
    EXPECT_EQ(code, 0);
    const std::string help = readText(dir_ + "/help.out");
    EXPECT_NE(help.find(cli::exitCodesHelp()), std::string::npos) << help;
    EXPECT_NE(help.find(" 73  an output cannot be written"), std::string::npos) << help;
    std::tie(code, err) = run({"--version"}, "version");
    EXPECT_EQ(code, 0);
    EXPECT_EQ(readText(dir_ + "/version.out"), std::string("hotgauged ") + HOTGAUGE_VERSION + "\n");
}

// A connection storm at info: no line per connection, a summary that counts them all.
TEST_F(DaemonProcess, AConnectionStormIsSummarisedNotLoggedPerConnection) {
    const std::string errPath = dir_ + "/storm.err";
    std::vector<std::string> a = args();
    a[std::find(a.begin(), a.end(), "--log-level") - a.begin() + 1] = "info";
    DaemonChild d(a, {}, errPath);
    ASSERT_TRUE(waitForPort(d)) << readText(errPath);
    constexpr int kStorm = 300;  // and the one waitForPort made
    for (int i = 0; i < kStorm; ++i) {
        const int fd = testsupport::connectLoopback(port_);
        ASSERT_GE(fd, 0) << i;
        ::close(fd);
    }
    // The summary comes within its 10 s period; every connection is in it.
    auto connectionsSummarised = [&] {
        int n = 0;
        const std::string log = readText(errPath);
        for (size_t p = log.find(" Modbus connection"); p != std::string::npos;
             p = log.find(" Modbus connection", p + 1)) {
            const size_t start = log.rfind("] ", p) + 2;
            n += std::atoi(log.c_str() + start);
        }
        return n;
    };
    for (int i = 0; i < 300 && connectionsSummarised() < kStorm + 1; ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
    EXPECT_EQ(connectionsSummarised(), kStorm + 1) << readText(errPath);
    const std::string log = readText(errPath);
    int plcLines = 0;
    std::istringstream lines(log);
    for (std::string l; std::getline(lines, l);)
        plcLines += l.find("[modbus]") != std::string::npos || l.find("[plc]") != std::string::npos;
    EXPECT_LE(plcLines, 6) << log;  // the server's start line and a summary or two
    EXPECT_EQ(d.terminate(), 0);
}

}  // namespace
}  // namespace hotgauge
