// The real hotgauged as a plant runs it: on a replay (the same diameters as `hotgauge measure`),
// on bad input (clear error, right exit code, nothing started), and on two V4L2 cameras (the
// fake device of docs/cameras.md) with one pulled out and put back.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "config/config.h"
#include "io/modbus_words.h"
#include "io/mono_clock.h"
#include "tests/daemon/notify_listener.h"
#include "tests/modbus/raw_client.h"
#include "tests/support/child_process.h"
#include "tests/support/daemon_run.h"
#include "tests/support/loopback.h"
#include "tests/support/pymodbus.h"
#include "tests/support/station.h"
#include "tests/support/tool_run.h"

namespace hotgauge {
namespace {

namespace fs = std::filesystem;
using testsupport::quote;
using testsupport::readCsv;
using testsupport::readText;
using testsupport::replayDaemonArgs;
using testsupport::runCommand;
using testsupport::runTool;
using testsupport::writeDaemonConfig;

using io::monoNowNs;

int countOf(const std::string& text, const std::string& what) {
    int n = 0;
    for (size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
    return n;
}

using testsupport::DaemonChild;
using testsupport::freeLoopbackPort;
using testsupport::loopbackPortAnswers;

// A folder per process (ctest runs each case alone) holding a copy of the shared station.
class Daemon : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        dir_ = testsupport::freshTempDir("daemon");
        // The shared station's recording and calibration (tests/support/station.h), a copy of its own.
        ASSERT_TRUE(testsupport::copyReplayFromStation(dir_));
    }
    static void TearDownTestSuite() { fs::remove_all(dir_); }
    static std::string dir_;
};
std::string Daemon::dir_;

TEST_F(Daemon, ReplayAtMaxPaceWritesTheSameCsvAsMeasure) {
    const auto m = runTool("measure --calibration " + quote(dir_ + "/cal.yaml") + " --recording " +
                           quote(dir_ + "/recording") + " --csv " + quote(dir_ + "/measure.csv"));
    ASSERT_EQ(m.exitCode, 0) << m.err;
    // Each daemon of the suite serves its own port: ctest runs the cases side by side.
    DaemonChild d(
        {"--calibration", dir_ + "/cal.yaml", "--replay", dir_ + "/recording", "--pace", "max", "--csv",
         dir_ + "/daemon.csv", "--modbus-bind", "127.0.0.1:" + std::to_string(freeLoopbackPort())},
        {}, dir_ + "/replay.err");
    ASSERT_EQ(d.wait(300), 0) << readText(dir_ + "/replay.err");
    const std::string want = readText(dir_ + "/measure.csv");
    EXPECT_EQ(readText(dir_ + "/daemon.csv"), want);
    EXPECT_GE(countOf(want, "\n"), 8);  // header and the pairs
    EXPECT_NE(readText(dir_ + "/replay.err").find("measured to its end"), std::string::npos);
}

// The same under an artificially slowed stage (the register stage stalled 1.5 s as the replay
// starts, the test hook of docs/operations.md): the rings fill behind it and the pair stage then
// takes several frames of each camera at once. The pairing wait is one frame period here, so
// that frames queued two deep would expire, as four deep did with the default on a loaded
// machine; a replay at max pace waits for every pair instead.
TEST_F(Daemon, ReplayAtMaxPaceBehindAStalledStageWritesEveryPair) {
    const auto m = runTool("measure --calibration " + quote(dir_ + "/cal.yaml") + " --recording " +
                           quote(dir_ + "/recording") + " --csv " + quote(dir_ + "/stall_measure.csv"));
    ASSERT_EQ(m.exitCode, 0) << m.err;
    std::ofstream(dir_ + "/stall.yaml") << "version: 1\npairing: {max_wait_ms: 34}\n";
    DaemonChild d({"--config", dir_ + "/stall.yaml", "--calibration", dir_ + "/cal.yaml", "--replay",
                   dir_ + "/recording", "--pace", "max", "--csv", dir_ + "/stall.csv", "--modbus-bind",
                   "127.0.0.1:" + std::to_string(freeLoopbackPort())},
                  {"HOTGAUGE_TEST_STALL=register:0:1500"}, dir_ + "/stall.err");
    ASSERT_EQ(d.wait(300), 0) << readText(dir_ + "/stall.err");
    EXPECT_NE(readText(dir_ + "/stall.err").find("stalling the register stage"), std::string::npos)
        << readText(dir_ + "/stall.err");
    EXPECT_EQ(readText(dir_ + "/stall.csv"), readText(dir_ + "/stall_measure.csv"))
        << readText(dir_ + "/stall.err");
    // The summary shows every way a frame can miss being measured (the pairs lost before were unpaired).
    const std::string err = readText(dir_ + "/stall.err");
    EXPECT_NE(err.find("left up (0 dropped, 0 unpaired, 0 bad frames), right up (0 dropped, 0 unpaired"),
              std::string::npos)
        << err;
}

// A restart (a watchdog's, a reboot's) appends to the CSV: the history stays, the header is not
// repeated. A file with another header is refused (exit 73) and left as it was.
TEST_F(Daemon, TheCsvIsAppendedAcrossRestartsAndAForeignOneIsRefused) {
    const auto m = runTool("measure --calibration " + quote(dir_ + "/cal.yaml") + " --recording " +
                           quote(dir_ + "/recording") + " --csv " + quote(dir_ + "/append_measure.csv"));
    ASSERT_EQ(m.exitCode, 0) << m.err;
    const std::string once = readText(dir_ + "/append_measure.csv");
    const std::string rows = once.substr(once.find('\n') + 1);
    const std::string csv = dir_ + "/append.csv";
    for (int run = 0; run < 2; ++run) {
        DaemonChild d({"--calibration", dir_ + "/cal.yaml", "--replay", dir_ + "/recording", "--pace", "max",
                       "--csv", csv, "--modbus-bind", "127.0.0.1:" + std::to_string(freeLoopbackPort())},
                      {}, dir_ + "/append.err");
        ASSERT_EQ(d.wait(300), 0) << readText(dir_ + "/append.err");
    }
    EXPECT_EQ(readText(csv), once + rows);

    const std::string foreign = dir_ + "/foreign.csv";
    std::ofstream(foreign) << "time;diameter\n1;190\n";
    DaemonChild d({"--calibration", dir_ + "/cal.yaml", "--replay", dir_ + "/recording", "--pace", "max",
                   "--csv", foreign, "--modbus-bind", "127.0.0.1:" + std::to_string(freeLoopbackPort())},
                  {}, dir_ + "/foreign.err");
    EXPECT_EQ(d.wait(120), 73);
    const std::string err = readText(dir_ + "/foreign.err");
    EXPECT_NE(err.find(foreign + ": its first line is not the header"), std::string::npos) << err;
    EXPECT_NE(err.find("move it away"), std::string::npos) << err;
    EXPECT_EQ(readText(foreign), "time;diameter\n1;190\n");
}

// An upgrade: the file of the version before the uncertainties (its header ends at time_utc) must
// not stop the daemon. It is set aside as FILE.1, as a rotation would, with one log line, and a
// new file begun with the whole header; the old rows are kept as they were.
TEST_F(Daemon, ACsvOfThePreviousVersionIsSetAsideAtAnUpgrade) {
    const auto m = runTool("measure --calibration " + quote(dir_ + "/cal.yaml") + " --recording " +
                           quote(dir_ + "/recording") + " --csv " + quote(dir_ + "/upgrade_measure.csv"));
    ASSERT_EQ(m.exitCode, 0) << m.err;
    const std::string want = readText(dir_ + "/upgrade_measure.csv");
    const std::string header = want.substr(0, want.find('\n'));
    const std::string previous = header.substr(0, header.find(",diameter_sigma_mm")) + "\n";
    ASSERT_EQ(previous.substr(previous.size() - 10), ",time_utc\n") << previous;
    const std::string oldRows = "1000,0,0,190.0100,nan,250.000,nan,40,0.0100,1,2026-12-19T03:20:28.123Z\n";
    const std::string csv = dir_ + "/upgrade.csv";
    std::ofstream(csv) << previous << oldRows;
    DaemonChild d({"--calibration", dir_ + "/cal.yaml", "--replay", dir_ + "/recording", "--pace", "max",
                   "--csv", csv, "--modbus-bind", "127.0.0.1:" + std::to_string(freeLoopbackPort())},
                  {}, dir_ + "/upgrade.err");
    ASSERT_EQ(d.wait(300), 0) << readText(dir_ + "/upgrade.err");
    EXPECT_EQ(readText(csv), want);
    EXPECT_EQ(readText(csv + ".1"), previous + oldRows);
    const std::string err = readText(dir_ + "/upgrade.err");
    EXPECT_EQ(countOf(err, csv +
                               ": written by an earlier version (its header lacks the columns "
                               "diameter_sigma_mm,height_sigma_mm): moved to " +
                               csv + ".1, a new file begun"),
              1)
        << err;
}

// Rotation as configured (output.csv_max_mb, output.csv_keep_count): every file starts with the
// header and stays within the size, and the newest files hold the newest rows in order.
TEST_F(Daemon, TheCsvIsRotatedAtItsSizeKeepingTheNewestFiles) {
    const auto m = runTool("measure --calibration " + quote(dir_ + "/cal.yaml") + " --recording " +
                           quote(dir_ + "/recording") + " --csv " + quote(dir_ + "/rotate_measure.csv"));
    ASSERT_EQ(m.exitCode, 0) << m.err;
    std::istringstream in(readText(dir_ + "/rotate_measure.csv"));
    std::string header;
    std::getline(in, header);
    std::vector<std::string> rows;
    for (std::string line; std::getline(in, line);) rows.push_back(line);
    ASSERT_GE(rows.size(), 8u);
    // Room for the header and two rows a file (rows are about the same length).
    const size_t maxBytes = header.size() + 1 + 2 * (rows[0].size() + 1) + 4;
    std::ofstream(dir_ + "/rotate.yaml")
        << "version: 1\noutput: {csv_max_mb: " << maxBytes * 1e-6 << ", csv_keep_count: 2}\n";
    const std::string csv = dir_ + "/rotate.csv";
    DaemonChild d({"--config", dir_ + "/rotate.yaml", "--calibration", dir_ + "/cal.yaml", "--replay",
                   dir_ + "/recording", "--pace", "max", "--csv", csv, "--modbus-bind",
                   "127.0.0.1:" + std::to_string(freeLoopbackPort())},
                  {}, dir_ + "/rotate.err");
    ASSERT_EQ(d.wait(300), 0) << readText(dir_ + "/rotate.err");
    std::vector<std::string> kept;  // oldest file first
    for (const std::string& f : {csv + ".2", csv + ".1", csv}) {
        const std::string text = readText(f);
        EXPECT_LE(text.size(), maxBytes) << f;
        EXPECT_EQ(text.rfind(header + "\n", 0), 0u) << f;
        std::istringstream lines(text.substr(std::min(text.size(), header.size() + 1)));
        for (std::string line; std::getline(lines, line);) kept.push_back(line);
    }
    EXPECT_FALSE(fs::exists(csv + ".3"));
    ASSERT_GE(kept.size(), 4u);
    ASSERT_LE(kept.size(), rows.size());
    EXPECT_EQ(kept,
              std::vector<std::string>(rows.end() - static_cast<std::ptrdiff_t>(kept.size()), rows.end()));
}

// A CSV that cannot take a single row (/dev/full: every write fails with ENOSPC): the daemon
// measures on, says so once, and counts every row it could not write in its summary (the STATUS
// line says the same, from the same figures).
TEST_F(Daemon, RowsTheDiskCannotTakeAreCountedAndSaidOnce) {
    DaemonChild d({"--calibration", dir_ + "/cal.yaml", "--replay", dir_ + "/recording", "--pace", "max",
                   "--csv", "/dev/full", "--modbus-bind", "127.0.0.1:" + std::to_string(freeLoopbackPort())},
                  {}, dir_ + "/full.err");
    ASSERT_EQ(d.wait(300), 0) << readText(dir_ + "/full.err");
    const std::string err = readText(dir_ + "/full.err");
    EXPECT_EQ(countOf(err, "could not write rows"), 1) << err;
    EXPECT_EQ(countOf(err, "(disk full)"), 1) << err;
    const auto pairs = static_cast<int>(readCsv(dir_ + "/recording/left_timestamps.csv").size()) - 1;
    EXPECT_NE(err.find("CSV NOT WRITING, " + std::to_string(pairs) + " rows not written"), std::string::npos)
        << err;
}

TEST_F(Daemon, BadInputGetsItsExitCodeAndAClearMessage) {
    // A config error: exit 78 (systemd's RestartPreventExitStatus), naming file, line and key.
    std::ofstream(dir_ + "/bad.yaml") << "version: 1\npairing:\n  tolerance_ms: -3\n";
    DaemonChild bad({"--config", dir_ + "/bad.yaml"}, {}, dir_ + "/bad.err");
    EXPECT_EQ(bad.wait(60), 78);
    const std::string err = readText(dir_ + "/bad.err");
    EXPECT_NE(err.find("bad.yaml:3:17: pairing.tolerance_ms:"), std::string::npos) << err;
    EXPECT_EQ(err.find("measuring"), std::string::npos) << "it started anyway: " << err;

    // A calibration that is not there: exit 66, the file named.
    DaemonChild nocal({"--calibration", dir_ + "/missing.yaml", "--replay", dir_ + "/recording"}, {},
                      dir_ + "/nocal.err");
    EXPECT_EQ(nocal.wait(60), 66);
    EXPECT_NE(readText(dir_ + "/nocal.err").find("missing.yaml"), std::string::npos)
        << readText(dir_ + "/nocal.err");

    // A recording folder that is not there: exit 66.
    DaemonChild norec({"--calibration", dir_ + "/cal.yaml", "--replay", dir_ + "/nowhere"}, {},
                      dir_ + "/norec.err");
    EXPECT_EQ(norec.wait(60), 66);
    EXPECT_NE(readText(dir_ + "/norec.err").find("nowhere"), std::string::npos)
        << readText(dir_ + "/norec.err");

    // A calibration for other cameras (the live cameras' size differs): exit 78, both sizes named.
    std::ofstream(dir_ + "/v4l2.yaml")
        << "version: 1\nsource: {camera_mode: v4l2}\n"
           "cameras:\n  left: {width_px: 640, height_px: 480, device_path: /dev/video0}\n"
           "  right: {width_px: 640, height_px: 480, device_path: /dev/video1}\n";
    DaemonChild size({"--config", dir_ + "/v4l2.yaml", "--calibration", dir_ + "/cal.yaml"}, {},
                     dir_ + "/size.err");
    EXPECT_EQ(size.wait(60), 78);
    EXPECT_NE(readText(dir_ + "/size.err").find("640x480"), std::string::npos)
        << readText(dir_ + "/size.err");

    // A bad command line: 64.
    DaemonChild usage({"--pace", "slow"}, {}, dir_ + "/usage.err");
    EXPECT_EQ(usage.wait(60), 64);
}

// hotgauged on two fake V4L2 cameras (1352x760 GREY at 10 Hz, playing the recording), driven
// through the control file `ctl` ("unplug /dev/video1", "replug /dev/video1").
struct FakeCameraDaemon {
    std::string ctl, err, csv;
    std::unique_ptr<DaemonChild> process;

    explicit FakeCameraDaemon(const std::string& dir)
        : ctl(dir + "/cams.ctl"), err(dir + "/live.err"), csv(dir + "/live.csv") {
        const std::string conf = dir + "/cams.conf";
        std::ofstream(conf) << "/dev/video0 1352x760 GREY 10 images=" << dir << "/recording/left\n"
                            << "/dev/video1 1352x760 GREY 10 images=" << dir << "/recording/right\n";
        std::ofstream(ctl) << "";
        std::ofstream(dir + "/live.yaml")
            << "version: 1\nsource: {camera_mode: v4l2}\n"
               "station: {calibration_file: "
            << dir
            << "/cal.yaml}\n"
               "cameras:\n"
               "  left: {width_px: 1352, height_px: 760, device_path: /dev/video0, frame_rate_hz: 10}\n"
               "  right: {width_px: 1352, height_px: 760, device_path: /dev/video1, frame_rate_hz: 10}\n"
               "output: {csv_file: "
            << csv << "}\n";
        process = std::make_unique<DaemonChild>(
            std::vector<std::string>{"--config", dir + "/live.yaml", "--modbus-bind",
                                     "127.0.0.1:" + std::to_string(freeLoopbackPort())},
            std::vector<std::string>{std::string("LD_PRELOAD=") + HOTGAUGE_FAKE_V4L2_PRELOAD,
                                     "HOTGAUGE_FAKE_V4L2=" + conf, "HOTGAUGE_FAKE_V4L2_CONTROL=" + ctl},
            err);
    }
    void command(const std::string& line) const { std::ofstream(ctl, std::ios::app) << line << "\n"; }
    // A valid CSV row of a live camera: its time_utc (the 11th column) is given.
    static bool validLiveRow(const std::vector<std::string>& r) {
        return r.size() == 13 && r[0] != "timestamp_ns" && r[9] == "1" && r[10].size() == 24 &&
               r[10].back() == 'Z';
    }
    // Valid CSV rows with a left timestamp after `ns`.
    [[nodiscard]] int validRowsAfter(std::int64_t ns) const {
        int n = 0;
        for (const auto& r : readCsv(csv))
            if (validLiveRow(r) && std::stoll(r[0]) > ns) ++n;
        return n;
    }
};

// Two live cameras (the fake V4L2 device playing the recording's frames at 10 fps), the right
// one unplugged for 2 s: the daemon says so once, keeps running, says when it is back, and
// measures validly again within 5 s of the replug; SIGTERM then stops it with exit 0.
TEST_F(Daemon, ACameraUnpluggedAndPluggedBackIsReportedOnceAndMeasuredAgain) {
    FakeCameraDaemon cams(dir_);
    DaemonChild& d = *cams.process;
    // Measuring: valid rows appear (generous waits: the machine is shared).
    for (int i = 0; i < 600 && cams.validRowsAfter(0) < 5; ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
    ASSERT_GE(cams.validRowsAfter(0), 5) << readText(cams.err);

    cams.command("unplug /dev/video1");
    std::this_thread::sleep_for(std::chrono::milliseconds(2000));
    const std::int64_t replugNs = monoNowNs();
    cams.command("replug /dev/video1");
    // Valid again within 5 s of the camera returning (stamps are the kernel's CLOCK_MONOTONIC).
    int after = 0;
    for (int i = 0; i < 100 && after < 3; ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
        after = cams.validRowsAfter(replugNs);
    }
    EXPECT_GE(after, 3) << readText(cams.err);
    int within5s = 0;
    for (const auto& r : readCsv(cams.csv))
        if (FakeCameraDaemon::validLiveRow(r)) {
            const std::int64_t t = std::stoll(r[0]);
            within5s += t > replugNs && t < replugNs + 5'000'000'000LL;
        }
    EXPECT_GE(within5s, 1);
    EXPECT_EQ(d.terminate(), 0) << readText(cams.err);
    const std::string log = readText(cams.err);
    EXPECT_EQ(countOf(log, "/dev/video1[right] lost"), 1) << log;
    EXPECT_EQ(countOf(log, "/dev/video1[right] is back"), 1) << log;
    EXPECT_EQ(countOf(log, "/dev/video0[left] lost"), 0) << log;
    EXPECT_NE(log.find("SIGTERM: stopping"), std::string::npos) << log;
}

// What the daemon holds of the system: open descriptors, threads, resident KiB (/proc/PID).
struct ProcessHoldings {
    int fds = 0, threads = 0;
    long rssKiB = 0;
    std::string fdTargets;  // what each descriptor is, for the failure message
};
ProcessHoldings holdings(pid_t pid) {
    ProcessHoldings h;
    const std::string proc = "/proc/" + std::to_string(pid);
    for (const auto& e : fs::directory_iterator(proc + "/fd")) {
        ++h.fds;
        std::error_code ec;
        h.fdTargets += e.path().filename().string() + " -> " + fs::read_symlink(e.path(), ec).string() + "\n";
    }
    for ([[maybe_unused]] const auto& e : fs::directory_iterator(proc + "/task")) ++h.threads;
    std::ifstream in(proc + "/status");
    for (std::string line; std::getline(in, line);)
        if (line.rfind("VmRSS:", 0) == 0) h.rssKiB = std::atol(line.c_str() + 6);
    return h;
}

// The 100 unplug/replug cycles on the real daemon: each outage logged once and each
// return once, and afterwards the same descriptors and threads as after the first cycle, and
// resident memory within 6 MiB: anything of a buffer's size lost per cycle (60 KiB; a camera's
// frame pool alone is 10 MiB, one band image ~1 MiB) exceeds it after 100 cycles. The least
// resident size of 2 s of looks still moves by up to ~4 MiB between looks without any trend
// (2026-12-15, every 20 cycles: 150.6, 151.0, 150.0, 149.5, 152.3 MiB; the first cycle's 148.8):
// the heap's free blocks of the band images in flight are not handed back each time. Under ASan,
// whose quarantine keeps freed memory, LeakSanitizer at exit stands in for the memory check.
TEST_F(Daemon, AHundredUnplugsLeaveNoDescriptorThreadOrMemoryBehind) {
    FakeCameraDaemon cams(dir_);
    DaemonChild& d = *cams.process;
    for (int i = 0; i < 600 && cams.validRowsAfter(0) < 3; ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
    ASSERT_GE(cams.validRowsAfter(0), 3) << readText(cams.err);
    // Waits until the log holds `n` lines with `what` (20 s at most: the machine is shared).
    auto waitForLog = [&](const std::string& what, int n) {
        for (int i = 0; i < 1000 && countOf(readText(cams.err), what) < n; ++i)
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
        return countOf(readText(cams.err), what);
    };
    // The same state each time the holdings are taken: both cameras streaming, measuring again.
    auto measuringAgain = [&] {
        const std::int64_t ns = monoNowNs();
        for (int i = 0; i < 100 && cams.validRowsAfter(ns) < 3; ++i)
            std::this_thread::sleep_for(std::chrono::milliseconds(100));
        EXPECT_GE(cams.validRowsAfter(ns), 3) << readText(cams.err);
        // The least of forty looks 50 ms apart (2 s, some 20 pairs): a pair in flight maps and
        // unmaps a few MiB of band images — more of them at once on a loaded machine — and the
        // fake device opens its control file now and then; a leak stays.
        ProcessHoldings least = holdings(d.pid());
        for (int k = 0; k < 39; ++k) {
            std::this_thread::sleep_for(std::chrono::milliseconds(50));
            const ProcessHoldings h = holdings(d.pid());
            if (h.fds < least.fds) least.fds = h.fds, least.fdTargets = h.fdTargets;
            least.threads = std::min(least.threads, h.threads);
            least.rssKiB = std::min(least.rssKiB, h.rssKiB);
        }
        return least;
    };
    ProcessHoldings before;
    constexpr int kCycles = 101;  // the first one warms up (the reconnect path's first allocations)
    for (int i = 1; i <= kCycles; ++i) {
        cams.command("unplug /dev/video1");
        ASSERT_EQ(waitForLog("/dev/video1[right] lost", i), i) << "cycle " << i << "\n" << readText(cams.err);
        cams.command("replug /dev/video1");
        ASSERT_EQ(waitForLog("/dev/video1[right] is back", i), i) << "cycle " << i << "\n"
                                                                  << readText(cams.err);
        if (i == 1) before = measuringAgain();
    }
    const ProcessHoldings after = measuringAgain();
    EXPECT_EQ(after.fds, before.fds) << "before:\n" << before.fdTargets << "after:\n" << after.fdTargets;
    EXPECT_EQ(after.threads, before.threads);
#if !defined(__SANITIZE_ADDRESS__)
    EXPECT_LT(after.rssKiB - before.rssKiB, 6 * 1024)
        << "resident " << before.rssKiB << " -> " << after.rssKiB << " KiB";
#endif
    EXPECT_EQ(d.terminate(), 0) << readText(cams.err);
    EXPECT_EQ(countOf(readText(cams.err), "/dev/video0[left] lost"), 0);
}

// ---- as a systemd service: the notify protocol through a NOTIFY_SOCKET this test owns -----------

// systemctl status says when the CSV cannot take rows, with the count (the replay looping at its
// recorded pace into /dev/full, where every write fails with ENOSPC).
TEST_F(Daemon, TheStatusLineCountsRowsTheCsvCouldNotTake) {
    testsupport::NotifyListener listener;
    std::vector<std::string> args =
        replayDaemonArgs(dir_, freeLoopbackPort(), writeDaemonConfig(dir_ + "/full.yaml", dir_));
    args.insert(args.end(), {"--csv", "/dev/full"});
    DaemonChild d(args, {"NOTIFY_SOCKET=" + listener.notifySocket()}, dir_ + "/fullstatus.err");
    std::optional<std::string> status;
    for (std::size_t from = 0, at = 0;; from = at + 1) {
        const auto m = listener.waitFor("STATUS=", std::chrono::seconds(60), from, &at);
        if (!m) break;
        if (const auto v = m->value("STATUS"); v && v->find("CSV NOT WRITING, ") != std::string::npos) {
            status = v;
            break;
        }
    }
    ASSERT_TRUE(status) << readText(dir_ + "/fullstatus.err");
    EXPECT_NE(status->find(" rows not written"), std::string::npos) << *status;
    EXPECT_EQ(d.terminate(), 0);
    EXPECT_EQ(countOf(readText(dir_ + "/fullstatus.err"), "could not write rows"), 1)
        << readText(dir_ + "/fullstatus.err");
}

TEST_F(Daemon, NotifiesReadyOnlyOnceServingFeedsTheWatchdogAndStopsCleanly) {
    testsupport::NotifyListener listener;
    const int port = freeLoopbackPort();
    const std::int64_t periodUs = 4'000'000;
    DaemonChild d(replayDaemonArgs(dir_, port, writeDaemonConfig(dir_ + "/svc.yaml", dir_)),
                  {"NOTIFY_SOCKET=" + listener.notifySocket(), "WATCHDOG_USEC=" + std::to_string(periodUs)},
                  dir_ + "/svc.err");
    const auto ready = listener.waitFor("READY=1", std::chrono::seconds(120));
    ASSERT_TRUE(ready) << readText(dir_ + "/svc.err");
    EXPECT_TRUE(loopbackPortAnswers(port)) << "READY before the registers were served";
    EXPECT_EQ(ready->senderPid, d.pid());
    // A run of watchdog pings: every gap at most half the period + 10 %.
    std::size_t from = 0;
    std::vector<std::int64_t> pings;
    while (pings.size() < 5) {
        std::size_t at = 0;
        const auto m = listener.waitFor("WATCHDOG=1", std::chrono::seconds(30), from, &at);
        ASSERT_TRUE(m) << "no WATCHDOG=1 after " << pings.size() << " pings\n" << readText(dir_ + "/svc.err");
        pings.push_back(m->monoNs);
        from = at + 1;
    }
    for (size_t i = 1; i < pings.size(); ++i)
        EXPECT_LE(pings[i] - pings[i - 1], static_cast<std::int64_t>(periodUs * 1000 / 2 * 1.1))
            << "gap " << i;
    // STATUS: one line of at most 200 bytes saying diameter, cameras, alarms, rate.
    std::size_t at = 0;
    const auto st = listener.waitFor("STATUS=", std::chrono::seconds(30), from, &at);
    ASSERT_TRUE(st);
    const std::string status = *st->value("STATUS");
    EXPECT_LE(status.size(), 200u);
    EXPECT_EQ(status.find('\n'), std::string::npos);
    EXPECT_NE(status.find("cameras L ok R ok"), std::string::npos) << status;
    EXPECT_NE(status.find("pairs/s"), std::string::npos) << status;
    EXPECT_NE(status.find("alarms"), std::string::npos) << status;
    EXPECT_NE(status.find(" mm"), std::string::npos) << status;  // a diameter is being measured
    EXPECT_EQ(d.terminate(), 0) << readText(dir_ + "/svc.err");
    EXPECT_TRUE(listener.waitFor("STOPPING=1", std::chrono::seconds(5)));
}

// A stage that stops turning stops the pings within one watchdog period, and STATUS says which.
TEST_F(Daemon, AStalledStageStopsTheWatchdogPings) {
    testsupport::NotifyListener listener;
    const std::int64_t periodUs = 2'000'000;
    DaemonChild d(replayDaemonArgs(dir_, freeLoopbackPort(), writeDaemonConfig(dir_ + "/stall.yaml", dir_)),
                  {"NOTIFY_SOCKET=" + listener.notifySocket(), "WATCHDOG_USEC=" + std::to_string(periodUs),
                   "HOTGAUGE_TEST_STALL=fuse:3000:60000"},
                  dir_ + "/stall.err");
    std::size_t readyAt = 0;
    ASSERT_TRUE(listener.waitFor("READY=1", std::chrono::seconds(120), 0, &readyAt))
        << readText(dir_ + "/stall.err");
    // The fuse stage's stall. On a loaded machine under the sanitizers another stage can miss its
    // 1 s grace once at start (its first pair) and recover: a STALLED naming only it is skipped.
    std::optional<testsupport::NotifyMessage> stalled;
    for (std::size_t from = readyAt, at = 0;; from = at + 1) {
        stalled = listener.waitFor("STATUS=STALLED", std::chrono::seconds(60), from, &at);
        if (!stalled || stalled->value("STATUS")->find("thread fuse") != std::string::npos) break;
    }
    ASSERT_TRUE(stalled) << "no STALLED naming the fuse stage: " << readText(dir_ + "/stall.err");
    std::this_thread::sleep_for(std::chrono::milliseconds(3 * periodUs / 1000));
    // The stall began when the hook logged it; no ping later than one period after that.
    const std::string log = readText(dir_ + "/stall.err");
    ASSERT_NE(log.find("test hook: stalling the fuse stage"), std::string::npos) << log;
    std::int64_t lastPing = 0;
    for (const auto& m : listener.messages())
        if (m.hasLine("WATCHDOG=1")) lastPing = m.monoNs;
    EXPECT_GT(lastPing, 0);
    EXPECT_LE(lastPing, stalled->monoNs + periodUs * 1000) << "pings went on after the stall was seen";
    EXPECT_LT(lastPing, monoNowNs() - periodUs * 1000) << "pings still coming";
    EXPECT_NE(log.find("no longer fed"), std::string::npos) << log;
    EXPECT_EQ(d.terminate(), 0);
}

// Every bad config: exit 78, no READY, no port bound, no camera opened.
TEST_F(Daemon, ABadConfigSendsNoReadyBindsNoPortAndOpensNoCamera) {
    const int port = freeLoopbackPort();
    const std::string live =
        "source: {camera_mode: v4l2}\ncameras:\n"
        "  left: {width_px: 1352, height_px: 760, device_path: /dev/video0}\n"
        "  right: {width_px: 1352, height_px: 760, device_path: /dev/video1}\n"
        "plc: {listen_address: 127.0.0.1:" +
        std::to_string(port) + "}\n";
    const std::vector<std::string> bad = {
        "measurement: {min_abs_qr_percent: 120}\n",               // out of range
        "pairing: {tolerance_ms: 5}\npairing: {}\n",              // duplicate key
        "tolerance: {nominal_mm: 10, tolerance_minus_mm: 20}\n",  // cross-field rule
        "plc: {word_order_mode: ABDC}\n",                         // not a choice
        "plc: {listen_address: nowhere}\n",                       // not HOST:PORT
    };
    const std::string conf = dir_ + "/badcams.conf";
    std::ofstream(conf) << "/dev/video0 1352x760 GREY 10\n/dev/video1 1352x760 GREY 10\n";
    for (size_t i = 0; i < bad.size(); ++i) {
        SCOPED_TRACE(bad[i]);
        testsupport::NotifyListener listener;
        const std::string path = dir_ + "/bad" + std::to_string(i) + ".yaml";
        std::ofstream(path) << "version: 1\n" << live << bad[i];
        const std::string err = dir_ + "/bad" + std::to_string(i) + ".err";
        DaemonChild d({"--config", path, "--calibration", dir_ + "/cal.yaml"},
                      {"NOTIFY_SOCKET=" + listener.notifySocket(),
                       std::string("LD_PRELOAD=") + HOTGAUGE_FAKE_V4L2_PRELOAD, "HOTGAUGE_FAKE_V4L2=" + conf,
                       "HOTGAUGE_FAKE_V4L2_TRACE=1"},
                      err);
        EXPECT_EQ(d.wait(60), 78) << readText(err);
        const std::string text = readText(err);
        EXPECT_NE(text.find(path + ":"), std::string::npos) << text;  // file (and line) named
        EXPECT_EQ(text.find("open /dev/video"), std::string::npos) << "a camera was opened: " << text;
        EXPECT_FALSE(loopbackPortAnswers(port));
        EXPECT_FALSE(listener.waitFor("READY=1", std::chrono::milliseconds(200)));
    }
}

// SIGHUP: a good file applies what can change live and names what needs a restart; a bad one is
// refused and the running config stays; a hundred in ten seconds do no harm.
TEST_F(Daemon, ReloadAppliesAGoodFileRefusesABadOneAndSurvivesAHundred) {
    testsupport::NotifyListener listener;
    const std::string cfg = writeDaemonConfig(dir_ + "/reload.yaml", dir_);
    const std::string err = dir_ + "/reload.err";
    const int port = freeLoopbackPort();
    DaemonChild d(replayDaemonArgs(dir_, port, cfg), {"NOTIFY_SOCKET=" + listener.notifySocket()}, err);
    std::size_t at = 0;
    ASSERT_TRUE(listener.waitFor("READY=1", std::chrono::seconds(120), 0, &at)) << readText(err);

    writeDaemonConfig(cfg, dir_, "measurement: {min_abs_qr_percent: 25}\nplc: {unit_id: 7}\n");
    d.signal(SIGHUP);
    ASSERT_TRUE(listener.waitFor("RELOADING=1", std::chrono::seconds(30), at + 1, &at));
    ASSERT_TRUE(listener.waitFor("READY=1", std::chrono::seconds(30), at + 1, &at));
    for (int i = 0; i < 100 && readText(err).find("need a restart") == std::string::npos; ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
    std::string log = readText(err);
    EXPECT_NE(log.find("applied from the next measurement: measurement.min_abs_qr_percent"),
              std::string::npos)
        << log;
    EXPECT_NE(log.find("need a restart"), std::string::npos) << log;
    EXPECT_NE(log.find("plc.unit_id"), std::string::npos) << log;

    std::ofstream(cfg) << "version: 1\nmeasurement: {virtual_board_count: 1}\n";
    d.signal(SIGHUP);
    const auto refused = listener.waitFor("STATUS=reload refused", std::chrono::seconds(30), at + 1, &at);
    ASSERT_TRUE(refused) << readText(err);
    EXPECT_NE(refused->value("STATUS")->find("virtual_board_count"), std::string::npos)
        << *refused->value("STATUS");
    EXPECT_TRUE(d.running());

    // A file that parses but whose engine cannot be built is refused as a whole: its log level is
    // not taken either (a Modbus connection, logged at debug level, stays unlogged).
    writeDaemonConfig(cfg, dir_,
                      "logging: {level: debug}\nmeasurement: {srf_model_file: /nonexistent/m.yml.gz}\n");
    d.signal(SIGHUP);
    ASSERT_TRUE(listener.waitFor("STATUS=reload refused", std::chrono::seconds(30), at + 1, &at))
        << readText(err);
    ::close(testsupport::connectLoopback(port));
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    EXPECT_EQ(readText(err).find(" connected ("), std::string::npos) << readText(err);

    writeDaemonConfig(cfg, dir_, "measurement: {min_abs_qr_percent: 30}\n");
    for (int i = 0; i < 100; ++i) {
        d.signal(SIGHUP);
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    EXPECT_TRUE(d.running()) << readText(err);
    EXPECT_EQ(d.terminate(), 0) << readText(err);
    EXPECT_GE(countOf(readText(err), "SIGHUP:"), 50);
}

// ---- the PLC side with third-party clients ---------------------------------------------------------

std::string pymodbus(int port, const std::string& ops) {
    const auto r = runCommand(testsupport::pymodbusClientCommand(port, 1, ops));
    EXPECT_EQ(r.exitCode, 0) << r.out << r.err;
    return r.out;
}

std::string mbpoll(int port, const std::string& args) {
    const auto r = runCommand("mbpoll -m tcp -p " + std::to_string(port) + " -a 1 " + args);
    EXPECT_EQ(r.exitCode, 0) << r.out << r.err;
    return r.out;
}

// The value mbpoll prints for 1-based register `n` ("[1]: \t190.062").
double mbpollValue(const std::string& out, int n) {
    // Appended piece by piece: GCC 12 warns falsely (-Wrestrict) about "[" + std::string.
    std::string key = "[";
    key += std::to_string(n);
    key += "]:";
    const auto p = out.find(key);
    return p == std::string::npos ? std::nan("") : std::atof(out.c_str() + p + key.size());
}

double truthDiameterMm(const std::string& recording) {
    const auto rows = readCsv(recording + "/truth.csv");
    double sum = 0;
    int n = 0;
    for (size_t i = 1; i < rows.size(); ++i)
        if (rows[i].size() >= 3) sum += std::atof(rows[i][2].c_str()), ++n;
    return n ? sum / n : std::nan("");
}

// The measurement block 0..23 as a PLC reads it: diameter, height and their uncertainties.
struct BlockValues {
    double diameterMm, heightMm, diameterSigmaMm, heightSigmaMm;
};

// Whether the daemon's CSV (written once the planar branch is done, after the registers) has the
// row of the pair the registers show: every value within `tolMm` (the CSV's 4 and 3 decimals and
// how the client prints its floats). Waits a little for the row.
bool csvHasRowOf(const std::string& csv, const BlockValues& v, double tolMm) {
    auto near = [&](const std::string& text, double value, double tol) {
        return text != "nan" && std::fabs(std::atof(text.c_str()) - value) <= tol;
    };
    for (int i = 0; i < 50; ++i) {
        for (const auto& r : readCsv(csv))
            if (r.size() == 13 && r[9] == "1" && near(r[3], v.diameterMm, tolMm) &&
                near(r[5], v.heightMm, tolMm + 5e-4) && near(r[11], v.diameterSigmaMm, tolMm) &&
                near(r[12], v.heightSigmaMm, tolMm))
                return true;
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return false;
}

// mbpoll and pymodbus read the whole map from a daemon measuring a replay: the diameter within the
// accuracy target of the truth in every word order, its uncertainty (20..23) that of the CSV row
// of the same pair, sequence and heartbeat advancing, and the tolerance they write moving the
// alarms, kept for a restart.
TEST_F(Daemon, ThirdPartyClientsReadTheMapInEveryWordOrderAndSetTheTolerance) {
    const double truth = truthDiameterMm(dir_ + "/recording");
    ASSERT_NEAR(truth, 190.0, 1.0);
    for (const std::string order : {"ABCD", "CDAB", "BADC", "DCBA"}) {
        SCOPED_TRACE(order);
        testsupport::NotifyListener listener;
        const int port = freeLoopbackPort();
        const std::string csv = dir_ + "/plc-" + order + ".csv";
        fs::remove(csv);
        const std::string cfg =
            writeDaemonConfig(dir_ + "/plc-" + order + ".yaml", dir_,
                              "plc: {word_order_mode: " + order +
                                  "}\ntolerance: {debounce_count: 2}\noutput: {csv_file: " + csv + "}\n");
        const std::string err = dir_ + "/plc-" + order + ".err";
        DaemonChild d(replayDaemonArgs(dir_, port, cfg), {"NOTIFY_SOCKET=" + listener.notifySocket()}, err);
        ASSERT_TRUE(listener.waitFor("READY=1", std::chrono::seconds(120))) << readText(err);
        // Wait for a valid measurement (status bit 0) through pymodbus.
        bool valid = false;
        for (int i = 0; i < 100 && !valid; ++i) {
            const std::string out = pymodbus(port, "hr:6:1");
            valid = out.rfind("hr 6 ", 0) == 0 && (std::atoi(out.c_str() + 5) & 1);
            if (!valid) std::this_thread::sleep_for(std::chrono::milliseconds(100));
        }
        ASSERT_TRUE(valid) << readText(err);
        // pymodbus' own decoder in that word order: the diameter and the height.
        const std::string f = pymodbus(port, "f32:0:" + order + " f32:2:" + order);
        const double diameter = std::atof(f.c_str() + f.find(order) + 4);
        EXPECT_NEAR(diameter, truth, 0.6) << f;
        EXPECT_NE(f.find("f32 2 " + order), std::string::npos) << f;
        // The whole block in one request, decoded in that word order: the uncertainties are those
        // of the CSV row of the same pair.
        {
            const std::string out = pymodbus(port, "hr:0:24");
            std::istringstream words(out.substr(out.rfind("hr 0 ", 0) == 0 ? 5 : out.size()));
            std::vector<std::uint16_t> w;
            for (unsigned x = 0; words >> x;) w.push_back(static_cast<std::uint16_t>(x));
            ASSERT_EQ(w.size(), 24u) << out;
            const io::WordOrder wo = *config::parseChoice<io::WordOrder>(order);
            const BlockValues v{io::decodeFloat32(&w[0], wo), io::decodeFloat32(&w[2], wo),
                                io::decodeFloat32(&w[20], wo), io::decodeFloat32(&w[22], wo)};
            EXPECT_GT(v.diameterSigmaMm, 0.0) << out;
            EXPECT_LE(v.diameterSigmaMm, 0.25) << out;  // measurement.max_diameter_sigma_mm
            EXPECT_TRUE(csvHasRowOf(csv, v, 6e-5)) << out << "\n" << readText(csv);
        }
        if (order == "ABCD") {
            // mbpoll (1-based: -r 1 is register 0; -B: big-endian words, ABCD) as a PLC programmer would.
            const std::string m = mbpoll(port, "-t 3:float -B -r 1 -c 3 -1 127.0.0.1");
            EXPECT_NEAR(mbpollValue(m, 1), truth, 0.6) << m;
            EXPECT_NEAR(mbpollValue(m, 5), mbpollValue(m, 1) - 190.0, 0.01) << m;  // deviation from nominal
            // The block 0..23 as 12 floats in one request (the status and counters read as nonsense
            // floats): 21 and 23 are the uncertainties of the pair whose diameter 1 shows.
            const std::string all = mbpoll(port, "-t 3:float -B -r 1 -c 12 -1 127.0.0.1");
            const BlockValues v{mbpollValue(all, 1), mbpollValue(all, 3), mbpollValue(all, 21),
                                mbpollValue(all, 23)};
            EXPECT_TRUE(csvHasRowOf(csv, v, 6e-4)) << all << "\n" << readText(csv);
            // Sequence (7) and heartbeat (8) advance; holding and input registers say the same.
            const std::string a = mbpoll(port, "-t 4 -r 8 -c 2 -1 127.0.0.1");
            std::this_thread::sleep_for(std::chrono::milliseconds(1500));
            const std::string b = mbpoll(port, "-t 3 -r 8 -c 2 -1 127.0.0.1");
            EXPECT_NE(mbpollValue(a, 8), mbpollValue(b, 8)) << a << b;
            // 15 ticks of 100 ms in 1.5 s; at least 5 even when the test machine starves the daemon's
            // threads (ticks missed are not made up): a heartbeat at its period, not per second.
            EXPECT_GE(static_cast<int>(mbpollValue(b, 9) - mbpollValue(a, 9)) & 0xFFFF, 5) << a << b;
            // The operator's view reads the same map.
            const auto w = runTool("watch --once --address 127.0.0.1:" + std::to_string(port));
            EXPECT_EQ(w.exitCode, 0) << w.err;
            const auto dpos = w.out.find("diameter");
            ASSERT_NE(dpos, std::string::npos) << w.out;
            EXPECT_NEAR(std::atof(w.out.c_str() + dpos + 8), truth, 0.6) << w.out;
            EXPECT_NE(w.out.find("in tolerance"), std::string::npos) << w.out;
            EXPECT_NE(w.out.find("left ok"), std::string::npos) << w.out;
            EXPECT_EQ(w.out.find("\033["), std::string::npos) << "colours in --once output";
            // mbpoll writes a new nominal (195 mm): the bar is now under tolerance.
            mbpoll(port, "-t 4:float -B -r 101 127.0.0.1 195.0");
            bool under = false;
            for (int i = 0; i < 100 && !under; ++i) {
                std::this_thread::sleep_for(std::chrono::milliseconds(100));
                under = std::atoi(pymodbus(port, "hr:6:1").c_str() + 5) & 4;
            }
            EXPECT_TRUE(under) << readText(err);
            // pymodbus puts it back (190.0f = 0x433E 0x0000) with the product id 7: the alarm clears.
            EXPECT_NE(pymodbus(port, "w16:100:17214,0 w6:108:7").find("w16 100 ok"), std::string::npos);
            bool clear = false;
            for (int i = 0; i < 100 && !clear; ++i) {
                std::this_thread::sleep_for(std::chrono::milliseconds(100));
                clear = !(std::atoi(pymodbus(port, "hr:6:1").c_str() + 5) & 4);
            }
            EXPECT_TRUE(clear) << readText(err);
            // A nonsense tolerance is refused with exception 03 and changes nothing.
            const std::string refused = pymodbus(port, "w16:102:49024,0");  // -1.0f
            EXPECT_NE(refused.find("exception 3"), std::string::npos) << refused << readText(err);
            const std::string kept = readText(dir_ + "/state/setpoints.yaml");
            EXPECT_NE(kept.find("nominal_mm: 190"), std::string::npos) << kept;
            EXPECT_NE(kept.find("product_id: 7"), std::string::npos) << kept;
            const std::string log = readText(err);
            EXPECT_NE(log.find("under-tolerance alarm ON"), std::string::npos) << log;
            EXPECT_NE(log.find("setpoints from the PLC: product 7"), std::string::npos) << log;
        }
        EXPECT_EQ(d.terminate(), 0) << readText(err);
    }
    // Nobody there: watch says so and exits 1.
    const auto gone = runTool("watch --once --address 127.0.0.1:" + std::to_string(freeLoopbackPort()));
    EXPECT_EQ(gone.exitCode, 1);
    EXPECT_NE(gone.err.find("cannot reach the gauge"), std::string::npos) << gone.err;
    // A restart keeps the PLC's setpoints.
    testsupport::NotifyListener listener;
    const int port = freeLoopbackPort();
    DaemonChild d(replayDaemonArgs(dir_, port, writeDaemonConfig(dir_ + "/plc-restart.yaml", dir_)),
                  {"NOTIFY_SOCKET=" + listener.notifySocket()}, dir_ + "/plc-restart.err");
    ASSERT_TRUE(listener.waitFor("READY=1", std::chrono::seconds(120)));
    const std::string kept = pymodbus(port, "hr:108:1");
    EXPECT_NE(kept.find("hr 108 7"), std::string::npos) << kept << readText(dir_ + "/plc-restart.err");
    EXPECT_EQ(d.terminate(), 0);
}

// ---- the PLC interface tells the truth ------------------------------------------------------------

// A daemon on the replay, serving on `port`, ready (READY=1); `extra` config lines.
struct ServingDaemon {
    ServingDaemon(const std::string& dir, const std::string& name, const std::string& extra, int port_)
        : port(port_),
          err(dir + "/" + name + ".err"),
          d(replayDaemonArgs(dir, port, writeDaemonConfig(dir + "/" + name + ".yaml", dir, extra)),
            {"NOTIFY_SOCKET=" + listener.notifySocket()}, err) {
        ready = listener.waitFor("READY=1", std::chrono::seconds(120)).has_value();
    }
    std::string log() const { return readText(err); }
    // Waits (bounded) for `text` in the log.
    bool logs(const std::string& text) const {
        for (int i = 0; i < 200; ++i) {
            if (log().find(text) != std::string::npos) return true;
            std::this_thread::sleep_for(std::chrono::milliseconds(50));
        }
        return false;
    }
    testsupport::NotifyListener listener;
    int port;
    std::string err;
    DaemonChild d;
    bool ready = false;
};

std::uint16_t reg16(int port, std::uint16_t addr) {
    io::testing::RawClient c(port);
    const auto w = c.readRegisters(3, addr, 1);
    EXPECT_TRUE(w.has_value());
    return w ? (*w)[0] : 0;
}

// The CSV rows the disk could not take reach the PLC: health register 50-51 (uint32, ABCD) counts
// them while the daemon writes into /dev/full (every write ENOSPC), and only grows.
TEST_F(Daemon, RowsTheCsvCouldNotTakeAreCountedInTheHealthRegisters) {
    ServingDaemon g(dir_, "csvfull", "output: {csv_file: /dev/full}\n", freeLoopbackPort());
    ASSERT_TRUE(g.ready) << g.log();
    auto notWritten = [&] {
        io::testing::RawClient c(g.port);
        const auto w = c.readRegisters(3, 50, 2);  // csv_rows_not_written (docs/registers.md)
        return w ? (static_cast<std::uint32_t>((*w)[0]) << 16) | (*w)[1] : 0u;
    };
    std::uint32_t first = 0;
    for (int i = 0; i < 100 && first == 0; ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
        first = notWritten();
    }
    EXPECT_GT(first, 0u) << g.log();
    std::this_thread::sleep_for(std::chrono::milliseconds(800));  // the replay goes on at 30 Hz
    EXPECT_GT(notWritten(), first) << g.log();
    EXPECT_TRUE(g.logs("could not write rows")) << g.log();
    EXPECT_EQ(g.d.terminate(), 0);
}

// Item 10: what a PLC programmer checks on day one, read as docs/registers.md's recipe reads it.
TEST_F(Daemon, FirstConnectionRecipeReadsIdentityAndTestPatternWithMbpollAndPymodbus) {
    for (const std::string order : {"ABCD", "CDAB"}) {
        SCOPED_TRACE(order);
        ServingDaemon g(dir_, "first-" + order, "plc: {word_order_mode: " + order + "}\n",
                        freeLoopbackPort());
        ASSERT_TRUE(g.ready) << g.log();
        // mbpoll counts from 1: -r 81 is register 80.
        const std::string ids = mbpoll(g.port, "-t 3 -r 81 -c 7 -1 127.0.0.1");
        EXPECT_EQ(mbpollValue(ids, 81), 4.0) << ids;  // the map's version (docs/registers.md)
        int major = -1, minor = -1, patch = -1;
        ASSERT_EQ(std::sscanf(HOTGAUGE_VERSION, "%d.%d.%d", &major, &minor, &patch), 3);
        EXPECT_EQ(mbpollValue(ids, 82), major) << ids;
        EXPECT_EQ(mbpollValue(ids, 83), minor) << ids;
        EXPECT_EQ(mbpollValue(ids, 84), patch) << ids;
        EXPECT_EQ(mbpollValue(ids, 87), 0x1234) << ids;
        // mbpoll's float: -B is ABCD, without it CDAB (low word first).
        const std::string f = mbpoll(
            g.port, std::string("-t 3:float ") + (order == "ABCD" ? "-B " : "") + "-r 85 -c 1 -1 127.0.0.1");
        EXPECT_EQ(mbpollValue(f, 85), 123456.0) << f;
        // pymodbus' decoder in that order, and the raw words.
        const std::string p = pymodbus(g.port, "f32:84:" + order + " ir:86:1");
        EXPECT_NE(p.find("f32 84 " + order + " 123456.0"), std::string::npos) << p;
        EXPECT_NE(p.find("ir 86 4660"), std::string::npos) << p;
        // The input is a replay: status bit 9 says so.
        EXPECT_TRUE(reg16(g.port, 6) & (1u << 9));
        if (order == "ABCD") {
            // Item 16: a request for unit 2 and one past the map leave a trace: counted in 56-59, logged
            // once.
            io::testing::RawClient c(g.port);
            for (int i = 0; i < 3; ++i) {
                ASSERT_TRUE(c.send(
                    io::testing::frame(static_cast<std::uint16_t>(i), 2, io::testing::readPdu(3, 0, 1))));
                ASSERT_TRUE(c.send(io::testing::frame(static_cast<std::uint16_t>(10 + i), 1,
                                                      io::testing::readPdu(3, 105, 10))));
                ASSERT_TRUE(c.recvFrame().has_value());  // exception 02 (the unit-2 request gets no answer)
            }
            bool counted = false;
            std::vector<std::uint16_t> w;
            for (int i = 0; i < 100 && !counted; ++i) {
                w = c.readRegisters(3, 56, 4).value_or(std::vector<std::uint16_t>(4, 0));
                counted = w == std::vector<std::uint16_t>({0, 3, 0, 3});
                if (!counted) std::this_thread::sleep_for(std::chrono::milliseconds(50));
            }
            EXPECT_TRUE(counted) << w[1] << " " << w[3];
            EXPECT_TRUE(g.logs("requests for unit 2 ignored (configured 1")) << g.log();
            EXPECT_EQ(countOf(g.log(), "requests for unit 2 ignored"), 1) << g.log();
            EXPECT_EQ(countOf(g.log(), "read registers 105..114: illegal data address"), 1) << g.log();
        }
        EXPECT_EQ(g.d.terminate(), 0) << g.log();
    }
}

// Item 11: a stopped daemon's heartbeat does not make up the ticks it missed, and the longest gap
// of the last minute shows the stop.
TEST_F(Daemon, HeartbeatCountsTicksServedAndTheGapRegisterShowsAStop) {
    ServingDaemon g(dir_, "beat", "", freeLoopbackPort());
    ASSERT_TRUE(g.ready) << g.log();
    io::testing::RawClient c(g.port);
    auto read = [&](std::uint16_t a, std::uint16_t n) {
        const auto w = c.readRegisters(3, a, n);
        EXPECT_TRUE(w.has_value());
        return w.value_or(std::vector<std::uint16_t>(n, 0));
    };
    const auto gapBefore = read(66, 2);
    EXPECT_LT((gapBefore[0] << 16 | gapBefore[1]), 1000) << "a gap of a second before any stop";
    const std::uint16_t h0 = read(8, 1)[0];
    const std::int64_t t0 = monoNowNs();
    g.d.signal(SIGSTOP);
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    const std::int64_t stoppedNs = monoNowNs() - t0;
    g.d.signal(SIGCONT);
    // The next tick after the stop: the heartbeat moves on by one, not by the 15 it missed.
    std::uint16_t h1 = h0;
    for (int i = 0; i < 400 && h1 == h0; ++i) {
        h1 = read(8, 1)[0];
        if (h1 == h0) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    const std::int64_t runningNs = monoNowNs() - t0 - stoppedNs;  // time the daemon could run
    const int served = static_cast<std::uint16_t>(h1 - h0);
    EXPECT_GE(served, 1);
    EXPECT_LE(served, 2 + runningNs / 100'000'000) << "missed ticks were made up in a burst";
    const auto gap = read(66, 2);
    const std::uint32_t gapMs = static_cast<std::uint32_t>(gap[0]) << 16 | gap[1];
    EXPECT_GE(gapMs, 1400u);
    EXPECT_LT(gapMs, 60000u);
    EXPECT_EQ(g.d.terminate(), 0) << g.log();
}

// Item 3: a state dir that cannot take the setpoints stops the start (73) or, when optional, is
// reported to the PLC; a save that fails while running is answered with exception 04.
TEST_F(Daemon, SetpointsThatCannotBeKeptAreNeverAcknowledged) {
    const std::string file = dir_ + "/state-is-a-file";
    std::ofstream(file) << "x";
    const int port = freeLoopbackPort();
    const std::string cfg = dir_ + "/state-file.yaml";
    std::ofstream(cfg) << "version: 1\nstation: {state_dir: " << file << "}\n";
    DaemonChild bad(replayDaemonArgs(dir_, port, cfg), {}, dir_ + "/state-file.err");
    EXPECT_EQ(bad.wait(120), 73);
    const std::string why = readText(dir_ + "/state-file.err");
    EXPECT_NE(why.find(file + " is not a folder"), std::string::npos) << why;
    EXPECT_FALSE(loopbackPortAnswers(port));

    std::ofstream(cfg) << "version: 1\nstation: {state_dir: " << file << ", state_dir_mode: optional}\n";
    {
        testsupport::NotifyListener listener;
        DaemonChild d(replayDaemonArgs(dir_, port, cfg), {"NOTIFY_SOCKET=" + listener.notifySocket()},
                      dir_ + "/state-optional.err");
        ASSERT_TRUE(listener.waitFor("READY=1", std::chrono::seconds(120)))
            << readText(dir_ + "/state-optional.err");
        EXPECT_TRUE(reg16(port, 6) & (1u << 10));
        EXPECT_EQ(reg16(port, 68), 0);
        EXPECT_NE(readText(dir_ + "/state-optional.err").find("not kept over a restart"), std::string::npos);
        EXPECT_EQ(d.terminate(), 0);
    }

    // A usable dir that stops being one while running: the save fails, the PLC hears 04.
    ServingDaemon g(dir_, "state-lost", "", freeLoopbackPort());
    ASSERT_TRUE(g.ready) << g.log();
    EXPECT_FALSE(reg16(g.port, 6) & (1u << 10));
    EXPECT_EQ(reg16(g.port, 68), 1);
    fs::remove_all(dir_ + "/state");
    std::ofstream(dir_ + "/state") << "in the way";
    EXPECT_NE(pymodbus(g.port, "w16:100:17219,0").find("w16 100 exception 4"), std::string::npos);  // 195.0f
    EXPECT_NE(pymodbus(g.port, "f32:100:ABCD").find("f32 100 ABCD 190.0"), std::string::npos);  // not applied
    EXPECT_TRUE(g.logs("refused (exception 04) and not applied"));
    const auto h = pymodbus(g.port, "hr:64:2");
    bool counted = false;
    for (int i = 0; i < 50 && !counted; ++i) {
        counted = pymodbus(g.port, "hr:64:2").find("hr 64 0 1") != std::string::npos;
        if (!counted) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    EXPECT_TRUE(counted) << h;
    EXPECT_EQ(g.d.terminate(), 0) << g.log();
    fs::remove(dir_ + "/state");
}

// Item 6: the config's tolerance setpoints are defaults: a reload applies them until the PLC
// writes, and then says that the PLC's stay.
TEST_F(Daemon, ReloadedToleranceAppliesUntilThePlcWritesThenThePlcsSetpointsStay) {
    ServingDaemon g(dir_, "reload-tol", "", freeLoopbackPort());
    ASSERT_TRUE(g.ready) << g.log();
    const std::string cfg = dir_ + "/reload-tol.yaml";
    writeDaemonConfig(cfg, dir_, "tolerance: {nominal_mm: 200}\n");
    g.d.signal(SIGHUP);
    EXPECT_TRUE(g.logs("applied from the next measurement: tolerance.nominal_mm")) << g.log();
    EXPECT_NE(pymodbus(g.port, "f32:100:ABCD").find("f32 100 ABCD 200.0"), std::string::npos);
    // The PLC writes its nominal (195.0f); a reload no longer moves it.
    EXPECT_NE(pymodbus(g.port, "w16:100:17219,0").find("w16 100 ok"), std::string::npos);
    writeDaemonConfig(cfg, dir_, "tolerance: {nominal_mm: 210}\n");
    g.d.signal(SIGHUP);
    EXPECT_TRUE(g.logs(
        "not applied: tolerance.nominal_mm: the PLC's setpoints stay in force (product 0, nominal 195.000"))
        << g.log();
    EXPECT_EQ(countOf(g.log(), "applied from the next measurement: tolerance.nominal_mm"), 1) << g.log();
    EXPECT_NE(pymodbus(g.port, "f32:100:ABCD").find("f32 100 ABCD 195.0"), std::string::npos);
    EXPECT_EQ(g.d.terminate(), 0) << g.log();
}

// tolerance.sigma_rule_mode through the real daemon: on, with a tolerance whose quarter (0.001 mm)
// is below every pair's sigma, no measurement is valid, in the registers (status bit 0, 0-1 NaN)
// as in the CSV, while the sequence counts on; a reload turning it off applies from the next
// measurement (the tolerance section is live) and valid diameters come back.
TEST_F(Daemon, TheSigmaRuleRefusesUnsureDiametersAndAReloadTurnsItOff) {
    const std::string csv = dir_ + "/sigma-rule.csv";
    fs::remove(csv);
    const std::string tight =
        "tolerance: {tolerance_minus_mm: 0.004, tolerance_plus_mm: 0.004, sigma_rule_mode: ";
    const std::string out = "}\noutput: {csv_file: " + csv + "}\n";
    ServingDaemon g(dir_, "sigma-rule", tight + "on" + out, freeLoopbackPort());
    ASSERT_TRUE(g.ready) << g.log();
    auto validRows = [&] {
        int n = 0;
        for (const auto& r : readCsv(csv)) n += r.size() == 13 && r[9] == "1";
        return n;
    };
    const std::uint16_t seq0 = reg16(g.port, 7);
    int validStatus = 0;
    for (int i = 0; i < 15; ++i) {
        validStatus += reg16(g.port, 6) & 1;
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    EXPECT_EQ(validStatus, 0);
    EXPECT_NE(reg16(g.port, 7), seq0) << "no measurement published: " << g.log();
    EXPECT_NE(pymodbus(g.port, "f32:0:ABCD").find("nan"), std::string::npos);
    const size_t rowsBefore = readCsv(csv).size();
    EXPECT_GT(rowsBefore, 1u) << g.log();
    EXPECT_EQ(validRows(), 0) << readText(csv);

    writeDaemonConfig(dir_ + "/sigma-rule.yaml", dir_, tight + "off" + out);
    g.d.signal(SIGHUP);
    EXPECT_TRUE(g.logs("applied from the next measurement: tolerance.sigma_rule_mode")) << g.log();
    bool valid = false;
    for (int i = 0; i < 100 && !valid; ++i) {
        valid = reg16(g.port, 6) & 1;
        if (!valid) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    EXPECT_TRUE(valid) << g.log();
    for (int i = 0; i < 50 && validRows() == 0; ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
    EXPECT_GT(validRows(), 0) << g.log();
    const auto rows = readCsv(csv);
    for (size_t i = 1; i < rowsBefore && i < rows.size(); ++i) EXPECT_EQ(rows[i][9], "0") << "row " << i;
    EXPECT_EQ(g.d.terminate(), 0) << g.log();
}

// Item 17: a damaged setpoints file (a duplicate key, a key with a line break) is kept aside under
// a new number at each start, its key escaped in the log; a killed save's temporary is removed.
TEST_F(Daemon, DamagedSetpointsFilesAreKeptAsideNumberedAndQuotedSafely) {
    const std::string state = dir_ + "/state";
    fs::create_directories(state);
    const std::string good =
        "format: hotgauge-setpoints\nversion: 1\nnominal_mm: 150\ntolerance_minus_mm: 1\n"
        "tolerance_plus_mm: 1\nwarning_fraction: 0.8\nproduct_id: 3\n";
    std::ofstream(state + "/setpoints.yaml") << good << "nominal_mm: 160\n";
    std::ofstream(state + "/setpoints.yaml.tmp.999999") << "half a save";
    {
        ServingDaemon g(dir_, "bad-1", "", freeLoopbackPort());
        ASSERT_TRUE(g.ready) << g.log();
        EXPECT_NE(g.log().find("nominal_mm: duplicate key (first at line 3)"), std::string::npos) << g.log();
        EXPECT_NE(g.log().find("kept as " + state + "/setpoints.yaml.bad.1"), std::string::npos) << g.log();
        EXPECT_NE(g.log().find("removed " + state + "/setpoints.yaml.tmp.999999"), std::string::npos)
            << g.log();
        EXPECT_EQ(g.d.terminate(), 0);
    }
    EXPECT_FALSE(fs::exists(state + "/setpoints.yaml.tmp.999999"));
    std::ofstream(state + "/setpoints.yaml")
        << good << "\"x\\n2026-01-01 00:00:00.000 error [plc] forged\": 1\n";
    {
        ServingDaemon g(dir_, "bad-2", "", freeLoopbackPort());
        ASSERT_TRUE(g.ready) << g.log();
        const std::string log = g.log();
        EXPECT_NE(log.find("x\\n2026-01-01 00:00:00.000 error [plc] forged: unknown key"), std::string::npos)
            << log;
        EXPECT_EQ(log.find("\n2026-01-01 00:00:00.000 error [plc] forged"), std::string::npos) << log;
        EXPECT_NE(log.find("kept as " + state + "/setpoints.yaml.bad.2"), std::string::npos) << log;
        EXPECT_EQ(g.d.terminate(), 0);
    }
    EXPECT_TRUE(fs::exists(state + "/setpoints.yaml.bad.1"));
    EXPECT_NE(readText(state + "/setpoints.yaml.bad.1").find("nominal_mm: 160"), std::string::npos);
}

}  // namespace
}  // namespace hotgauge
