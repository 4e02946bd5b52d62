// `hotgauge watch` against a pymodbus gauge stand-in serving chosen registers, and a real hotgauged killed
// mid-watch.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "io/modbus_words.h"
#include "pipeline/plc_interface.h"
#include "tests/modbus/raw_client.h"
#include "tests/support/child_process.h"
#include "tests/support/daemon_run.h"
#include "tests/support/pymodbus.h"
#include "tests/support/station.h"
#include "tests/support/tool_run.h"

namespace hotgauge {
namespace {

namespace fs = std::filesystem;
namespace reg = pipeline::reg;
using io::testing::RawClient;
using io::testing::waitUntil;
using testsupport::quote;
using testsupport::readText;
using testsupport::ToolRun;

// The gauge's registers as a running hotgauged would serve them (ABCD): a valid 190.015 mm (1-sigma
// 0.04 mm) against 190 -0.5/+0.5 mm, warning at 80 %, both cameras ok, a fresh measurement.
struct Registers {
    std::vector<std::uint16_t> r = std::vector<std::uint16_t>(reg::kTableSize, 0);
    Registers() {
        real(reg::kDiameter, 190.015f);
        real(reg::kDeviation, 0.015f);
        real(reg::kDiameterSigma, 0.0412f);
        real(reg::kHeightSigma, 0.6f);
        r[reg::kStatus] = pipeline::kStatusValid | pipeline::kStatusBarPresent | pipeline::kStatusLeftOk |
                          pipeline::kStatusRightOk | pipeline::kStatusCalibrated;
        r[reg::kSequence] = 100;
        r[reg::kHeartbeat] = 500;
        whole(reg::kAgeMs, 30);
        real(reg::kNominal, 190.0f);
        real(reg::kTolMinus, 0.5f);
        real(reg::kTolPlus, 0.5f);
        real(reg::kWarning, 0.8f);
        r[reg::kProductId] = 7;
    }
    void real(int at, float v, io::WordOrder o = io::WordOrder::ABCD) {
        io::encodeFloat32(v, o, &r[static_cast<size_t>(at)]);
    }
    void whole(int at, std::uint32_t v) {
        io::encodeUint32(v, io::WordOrder::ABCD, &r[static_cast<size_t>(at)]);
    }
};

// pymodbus (tests/modbus/pymodbus_server.py, one block for holding and input registers) serving
// what the test writes into it with FC 16, so every state of a gauge can be set exactly.
class FakeGauge {
  public:
    explicit FakeGauge(const std::string& dir) : server_(dir), port_(server_.port()) {
        EXPECT_NE(port_, 0) << "pymodbus did not start: " << server_.errors();
    }
    ~FakeGauge() { stopBeating(); }
    [[nodiscard]] int port() const { return port_; }
    [[nodiscard]] std::string address() const { return server_.address(); }

    // Both blocks the watch reads (0-49 and 100-109).
    bool serve(const Registers& regs) {
        RawClient c(port_);
        const std::vector<std::uint16_t> low(regs.r.begin(), regs.r.begin() + 50);
        const std::vector<std::uint16_t> sp(regs.r.begin() + reg::kSetpoints, regs.r.end());
        return write(c, 0, low) && write(c, reg::kSetpoints, sp);
    }
    // The heartbeat advancing as a running gauge's does (every 100 ms), until stopBeating().
    void beat(std::uint16_t from) {
        beating_ = true;
        beater_ = std::thread([this, from] {
            RawClient c(port_);
            // Bounded: a test that forgets to stop it ends it after a minute.
            for (std::uint16_t hb = from, i = 0; beating_ && i < 600; ++hb, ++i) {
                write(c, reg::kHeartbeat, {hb});
                std::this_thread::sleep_for(std::chrono::milliseconds(100));
            }
        });
    }
    void stopBeating() {
        beating_ = false;
        if (beater_.joinable()) beater_.join();
    }

  private:
    static bool write(RawClient& c, std::uint16_t start, const std::vector<std::uint16_t>& words) {
        if (!c.send(io::testing::frame(1, 1, io::testing::writeMultiplePdu(start, words)))) return false;
        const auto answer = c.recvFrame();
        return answer && answer->size() > 7 && (*answer)[7] == 0x10;
    }

    testsupport::PymodbusServer server_;
    int port_ = 0;
    std::atomic<bool> beating_{false};
    std::thread beater_;
};

// The screens one run printed (each begins with "hotgauge watch").
std::vector<std::string> screensOf(const std::string& out) {
    std::vector<std::string> screens;
    for (size_t at = out.find("hotgauge watch"); at != std::string::npos;) {
        const size_t next = out.find("hotgauge watch", at + 1);
        screens.push_back(out.substr(at, next == std::string::npos ? std::string::npos : next - at));
        at = next;
    }
    return screens;
}

// Runs the tool with its stdout into `out` as it goes (for a test that watches it grow); the exit code.
int runTo(const std::string& out, const std::string& args) {
    const int status = std::system(
        (quote(HOTGAUGE_TOOL) + " " + args + " > " + quote(out) + " 2> " + quote(out + ".err")).c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

bool has(const std::string& text, const std::string& what) { return text.find(what) != std::string::npos; }

class Watch : public ::testing::Test {
  protected:
    void SetUp() override { dir_ = testsupport::freshTempDir("watch_" + testsupport::currentTestName()); }
    void TearDown() override { fs::remove_all(dir_); }

    static ToolRun watch(const std::string& address, const std::string& args) {
        return testsupport::runTool("watch --plain --address " + address + " " + args);
    }
    // The last screen, which must be there.
    static std::string lastScreen(const ToolRun& r) {
        const std::vector<std::string> s = screensOf(r.out);
        EXPECT_FALSE(s.empty()) << r.out << r.err;
        return s.empty() ? std::string() : s.back();
    }

    std::string dir_;
};

TEST_F(Watch, ALiveGaugeShowsTheValueItsStateAndTheDebouncedAlarm) {
    FakeGauge g(dir_);
    ASSERT_TRUE(g.serve(Registers()));
    g.beat(500);
    const ToolRun r = watch(g.address(), "--count 3 --interval-ms 300 --no-bell");
    g.stopBeating();
    EXPECT_EQ(r.exitCode, 0) << r.err << r.out;
    const std::string s = lastScreen(r);
    EXPECT_TRUE(has(s, "190.015 ± 0.04 mm")) << s;
    EXPECT_TRUE(has(s, "value in tolerance")) << s;
    EXPECT_TRUE(has(s, "alarm      none (debounced")) << s;
    EXPECT_FALSE(has(r.out, "NOT LIVE")) << r.out;
    EXPECT_FALSE(has(s, "latched")) << s;
}

// The diameter's uncertainty (registers 20-21) after it: 2 decimals, 3 below 0.01 mm; nothing
// when it is NaN, nor from a gauge of map version 3 (its 20-21 are reserved and read 0).
TEST_F(Watch, TheDiameterShowsItsUncertaintyWhenTheGaugeGivesOne) {
    FakeGauge g(dir_);
    for (const auto& [sigma, shown] :
         std::vector<std::pair<float, std::string>>{{0.0062f, "190.015 ± 0.006 mm"},
                                                    {std::nanf(""), "190.015 mm"},
                                                    {0.0f, "190.015 mm"},
                                                    {0.1349f, "190.015 ± 0.13 mm"}}) {
        SCOPED_TRACE(shown);
        Registers regs;
        regs.real(reg::kDiameterSigma, sigma);
        ASSERT_TRUE(g.serve(regs));
        const ToolRun r = watch(g.address(), "--once");
        const std::string s = lastScreen(r);
        EXPECT_TRUE(has(s, "diameter   ")) << s;
        EXPECT_TRUE(has(s, shown)) << s;
        if (shown.find("±") == std::string::npos) {
            EXPECT_FALSE(has(s, "±")) << s;
        }
    }
}

TEST_F(Watch, AnUnreachableGaugeSaysSoAndExitsNonZero) {
    // A port nobody listens on: pymodbus's, after it is gone.
    std::string address;
    {
        FakeGauge g(dir_);
        address = g.address();
    }
    const ToolRun r = watch(address, "--count 2 --interval-ms 100");
    EXPECT_EQ(r.exitCode, 1) << r.err << r.out;
    const std::string s = lastScreen(r);
    EXPECT_TRUE(has(s, "GAUGE NOT LIVE")) << s;
    EXPECT_TRUE(has(s, "CANNOT REACH THE GAUGE")) << s;
    EXPECT_TRUE(has(r.err, "cannot reach the gauge at " + address + ": connecting: Connection refused"))
        << r.err;
    const ToolRun once = watch(address, "--once");
    EXPECT_EQ(once.exitCode, 1) << once.err << once.out;
}

TEST_F(Watch, AStoppedHeartbeatTakesTheValueOffTheScreen) {
    FakeGauge g(dir_);
    ASSERT_TRUE(g.serve(Registers()));  // the heartbeat stands at 500
    const ToolRun r = watch(g.address(), "--count 4 --interval-ms 500");
    EXPECT_EQ(r.exitCode, 1) << r.err << r.out;
    const std::vector<std::string> screens = screensOf(r.out);
    ASSERT_EQ(screens.size(), 4u) << r.out;
    EXPECT_TRUE(has(screens[0], "value in tolerance")) << screens[0];  // not yet judged: one reading
    const std::string s = screens.back();
    EXPECT_TRUE(has(s, "THE GAUGE HAS STOPPED: heartbeat (register 8) stuck at 500")) << s;
    EXPECT_TRUE(has(r.err, "is not live: heartbeat (register 8) stuck at 500")) << r.err;
    EXPECT_TRUE(has(s, "no value shown is current")) << s;
    EXPECT_TRUE(has(s, "(NOT current)")) << s;
    EXPECT_FALSE(has(s, "in tolerance")) << s;
    EXPECT_FALSE(has(s, "diameter   ")) << s;
}

TEST_F(Watch, AnOldMeasurementIsNotLive) {
    FakeGauge g(dir_);
    Registers regs;
    regs.whole(reg::kAgeMs, 5000);
    ASSERT_TRUE(g.serve(regs));
    const ToolRun r = watch(g.address(), "--once");
    EXPECT_EQ(r.exitCode, 1) << r.err << r.out;
    const std::string s = lastScreen(r);
    EXPECT_TRUE(has(s, "the last measurement is 5.0 s old")) << s;
    EXPECT_FALSE(has(s, "in tolerance")) << s;
}

TEST_F(Watch, OffScaleValuesPointOffTheBandAndRowsCarryTheTolerancesDecimals) {
    FakeGauge g(dir_);
    Registers regs;
    regs.real(reg::kTolMinus, 0.05f);  // rows 0.1 / 7 = 0.014 mm apart: three decimals
    regs.real(reg::kTolPlus, 0.05f);
    regs.real(reg::kDiameter, 190.5f);  // far above the plotted +0.05
    regs.r[reg::kStatus] |= pipeline::kStatusOver;
    ASSERT_TRUE(g.serve(regs));
    const ToolRun r = watch(g.address(), "--once");
    const std::string s = lastScreen(r);
    EXPECT_TRUE(has(s, "190.050 | ^")) << s;  // top row: an arrow, not a star at the edge
    EXPECT_TRUE(has(s, "189.964 |")) << s;
    EXPECT_TRUE(has(s, ">]")) << s;  // the band's marker points off its right end
    EXPECT_TRUE(has(s, "value OVER")) << s;
    EXPECT_TRUE(has(s, "alarm      OVER TOLERANCE")) << s;

    regs.real(reg::kDiameter, 189.0f);
    regs.r[reg::kStatus] &= static_cast<std::uint16_t>(~pipeline::kStatusOver);
    ASSERT_TRUE(g.serve(regs));
    const std::string low = lastScreen(watch(g.address(), "--once"));
    EXPECT_TRUE(has(low, "| v")) << low;
    EXPECT_TRUE(has(low, "[<")) << low;
    EXPECT_TRUE(has(low, "value UNDER")) << low;
    EXPECT_TRUE(has(low, "alarm      none")) << low;  // the debounced alarm is not up yet
}

TEST_F(Watch, AnAlarmHeldWhileTheValueIsInsideIsShownLatched) {
    FakeGauge g(dir_);
    Registers regs;
    regs.r[reg::kStatus] |= pipeline::kStatusUnder;  // the value, 190.015, is inside
    ASSERT_TRUE(g.serve(regs));
    g.beat(500);
    const ToolRun r = watch(g.address(), "--count 4 --interval-ms 400 --no-bell");
    g.stopBeating();
    EXPECT_EQ(r.exitCode, 0) << r.err << r.out;
    const std::vector<std::string> screens = screensOf(r.out);
    ASSERT_EQ(screens.size(), 4u) << r.out;
    EXPECT_FALSE(has(screens[0], "latched")) << screens[0];  // one poll could be the debounce
    const std::string s = screens.back();
    EXPECT_TRUE(has(s, "alarm      UNDER TOLERANCE")) << s;
    EXPECT_TRUE(has(s, "value in tolerance")) << s;
    EXPECT_TRUE(has(s, "latched — acknowledge at the PLC")) << s;
}

TEST_F(Watch, TheBellRingsOnceWhenAnAlarmRises) {
    FakeGauge g(dir_);
    Registers regs;
    ASSERT_TRUE(g.serve(regs));
    g.beat(500);
    for (const bool bell : {true, false}) {
        regs.r[reg::kStatus] &= static_cast<std::uint16_t>(~pipeline::kStatusOver);
        ASSERT_TRUE(g.serve(regs));
        const std::string out = dir_ + "/watch" + std::to_string(bell) + ".out";
        // The watch in the background; the alarm rises once it has shown two screens without it.
        std::thread w([&] {
            runTo(out, "watch --plain --address " + g.address() + " --count 10 --interval-ms 200" +
                           (bell ? "" : " --no-bell"));
        });
        const bool shown = waitUntil([&] { return screensOf(readText(out)).size() >= 2; }, 20000);
        regs.real(reg::kDiameter, 191.0f);
        regs.r[reg::kStatus] |= pipeline::kStatusOver;
        const bool served = g.serve(regs);
        w.join();
        ASSERT_TRUE(shown && served);
        const std::string text = readText(out);
        EXPECT_EQ(std::count(text.begin(), text.end(), '\a'), bell ? 1 : 0) << text;
        EXPECT_TRUE(has(screensOf(text).back(), "OVER TOLERANCE")) << text;
    }
    g.stopBeating();
}

TEST_F(Watch, SetpointsInAnotherWordOrderAreNamedNotPlotted) {
    FakeGauge g(dir_);
    ASSERT_TRUE(g.serve(Registers()));  // ABCD; read as CDAB 190.0 is 2e-41
    ToolRun r = watch(g.address(), "--once --word-order CDAB");
    std::string s = lastScreen(r);
    EXPECT_TRUE(has(s, "SETPOINTS NOT READABLE: check word order")) << s;
    EXPECT_FALSE(has(s, "trend")) << s;
    EXPECT_FALSE(has(s, "in tolerance")) << s;

    Registers zero;
    zero.real(reg::kNominal, 0.0f);  // a PLC that never wrote them
    ASSERT_TRUE(g.serve(zero));
    s = lastScreen(watch(g.address(), "--once"));
    EXPECT_TRUE(has(s, "SETPOINTS NOT READABLE: check word order")) << s;
    zero.real(reg::kNominal, std::nanf(""));
    ASSERT_TRUE(g.serve(zero));
    s = lastScreen(watch(g.address(), "--once"));
    EXPECT_TRUE(has(s, "SETPOINTS NOT READABLE: check word order")) << s;
}

// The real daemon on the station's looping replay, SIGKILLed while the watch is showing it.
TEST_F(Watch, AKilledDaemonTurnsTheWholeScreenAndTheExitCode) {
    ASSERT_TRUE(testsupport::copyReplayFromStation(dir_));
    fs::create_directories(dir_ + "/state");
    const std::string config = testsupport::writeDaemonConfig(dir_ + "/d.yaml", dir_);
    // A port of its own: pymodbus's, after it is gone.
    std::string address;
    {
        FakeGauge probe(dir_);
        address = probe.address();
    }
    const int port = std::stoi(address.substr(address.rfind(':') + 1));
    testsupport::DaemonChild daemon(testsupport::replayDaemonArgs(dir_, port, config), {},
                                    dir_ + "/daemon.err");
    ASSERT_TRUE(waitUntil([&] { return RawClient().connectTo(port); }, 120000))
        << readText(dir_ + "/daemon.err");
    const std::string out = dir_ + "/watch.out";
    int rc = -1;
    std::thread w([&] {
        rc = runTo(out, "watch --plain --no-bell --address " + address + " --count 12 --interval-ms 250");
    });
    const bool live = waitUntil([&] { return has(readText(out), "deviation"); }, 30000);  // a live value
    daemon.kill();
    w.join();
    ASSERT_TRUE(live) << readText(out) << readText(dir_ + "/daemon.err");
    EXPECT_EQ(rc, 1);
    const std::vector<std::string> screens = screensOf(readText(out));
    ASSERT_FALSE(screens.empty());
    const std::string s = screens.back();
    EXPECT_TRUE(has(s, "GAUGE NOT LIVE")) << s;
    EXPECT_TRUE(has(s, "CANNOT REACH THE GAUGE")) << s;
    EXPECT_FALSE(has(s, "deviation")) << s;
    EXPECT_FALSE(has(s, "diameter   ")) << s;
}

}  // namespace
}  // namespace hotgauge
