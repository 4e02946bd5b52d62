// `hotgauge watch`: the operator's terminal view, polling a gauge's registers as a PLC does.
#include <modbus/modbus.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <deque>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "common/args.h"
#include "io/modbus_words.h"
#include "pipeline/plc_interface.h"
#include "tools/commands.h"

namespace hotgauge::tools {
namespace {

namespace reg = pipeline::reg;
using Clock = std::chrono::steady_clock;

// A gauge whose heartbeat has not moved, or whose last measurement is older, than this is not
// live: the heartbeat advances every 100 ms and a running pipeline publishes at the pair rate.
constexpr double kStaleMs = 1000.0;
constexpr std::uint32_t kNoMeasurementYet = 0xFFFFFFFFu;  // age_ms before the first publication

volatile std::sig_atomic_t gStop = 0;
void onSignal(int) { gStop = 1; }

struct Snapshot {
    std::uint16_t r[reg::kTableSize] = {};
};

struct View {
    io::WordOrder order = io::WordOrder::ABCD;
    [[nodiscard]] double f(const Snapshot& s, int a) const { return io::decodeFloat32(s.r + a, order); }
    [[nodiscard]] std::uint32_t u(const Snapshot& s, int a) const { return io::decodeUint32(s.r + a, order); }
};

// Reads the whole map with the function codes a PLC uses: 04 for the measurement and health
// blocks, 03 for the setpoints.
std::string readAll(modbus_t* ctx, Snapshot& s) {
    if (modbus_read_input_registers(ctx, 0, 50, s.r) != 50)
        return std::string("reading registers 0-49: ") + modbus_strerror(errno);
    if (modbus_read_registers(ctx, reg::kSetpoints, reg::kSetpointBlock, s.r + reg::kSetpoints) !=
        reg::kSetpointBlock)
        return std::string("reading registers 100-109: ") + modbus_strerror(errno);
    return {};
}

void appendf(std::string& out, const char* format, ...) __attribute__((format(printf, 2, 3)));
void appendf(std::string& out, const char* format, ...) {
    char buf[1024];
    va_list ap;
    va_start(ap, format);
    const int n = std::vsnprintf(buf, sizeof buf, format, ap);
    va_end(ap);
    if (n > 0) out.append(buf, static_cast<size_t>(std::min<int>(n, sizeof buf - 1)));
}

struct Colours {
    const char *red = "", *yellow = "", *green = "", *dim = "", *off = "";
    explicit Colours(bool on) {
        if (!on) return;
        red = "\033[1;31m", yellow = "\033[1;33m", green = "\033[1;32m", dim = "\033[2m", off = "\033[0m";
    }
};

// Where a diameter stands against the setpoints by itself (the alarm bits are debounced, latched).
enum class ValueState { In, Warning, Under, Over };

struct Setpoints {
    double nominal = 0, minus = 0, plus = 0, warning = 0;

    // A float read in the wrong word order comes out 0, NaN or absurd (190.0 as CDAB is 2e-41):
    // a nominal under 1 mm, tolerances not below it or a warning fraction outside (0, 1].
    [[nodiscard]] bool readable() const {
        const auto within = [](double x, double lo, double hi) {
            return std::isfinite(x) && x > lo && x <= hi;
        };
        return within(nominal, 1.0, 1e5) && within(minus, 0, nominal) && within(plus, 0, nominal) &&
               within(warning, 0, 1.0);
    }
    [[nodiscard]] ValueState stateOf(double d) const {
        if (d < nominal - minus) return ValueState::Under;
        if (d > nominal + plus) return ValueState::Over;
        if (d < nominal - warning * minus || d > nominal + warning * plus) return ValueState::Warning;
        return ValueState::In;
    }
    // Decimals that tell apart the trend's rows (at least 2, one finer than a row's height).
    [[nodiscard]] int decimals(int rows) const {
        const double step = (plus + minus) / rows;
        return std::clamp(static_cast<int>(std::ceil(-std::log10(step))) + 1, 2, 6);
    }
};

Setpoints setpointsOf(const Snapshot& s, const View& v) {
    return {v.f(s, reg::kNominal), v.f(s, reg::kTolMinus), v.f(s, reg::kTolPlus), v.f(s, reg::kWarning)};
}

const char* valueStateText(ValueState s) {
    switch (s) {
        case ValueState::Under:
            return "UNDER";
        case ValueState::Over:
            return "OVER";
        case ValueState::Warning:
            return "in warning band";
        case ValueState::In:
            return "in tolerance";
    }
    return "";
}

// What the watch knows between polls: liveness evidence and the alarm history.
// (Plain flags, not std::optional: GCC 12 at -O3 warns of maybe-uninitialized optionals here.)
struct Tracker {
    bool haveHeartbeat = false;
    std::uint16_t heartbeat = 0;
    Clock::time_point heartbeatSince{};
    bool haveAlarms = false;  // alarmBits is from the last poll, which was live
    std::uint16_t alarmBits = 0;
    int latchedPolls = 0;  // consecutive polls with an alarm on while the value is in tolerance
    Clock::time_point latchedSince{};

    // Milliseconds the heartbeat has stood still (0 when it moved on this read).
    double heartbeatStillMs(std::uint16_t now, Clock::time_point t) {
        if (!haveHeartbeat || heartbeat != now) {
            haveHeartbeat = true;
            heartbeat = now;
            heartbeatSince = t;
        }
        return std::chrono::duration<double, std::milli>(t - heartbeatSince).count();
    }
};

constexpr std::uint16_t kAlarmBits =
    pipeline::kStatusUnder | pipeline::kStatusOver | pipeline::kStatusWarning;

// One poll's view of the gauge, rendered as one screen.
struct Screen {
    std::string target;
    bool reachable = false;
    std::string why;  // not reachable: the error; not live: what stopped
    Snapshot s;
    double heartbeatStillMs = 0;
    bool latched = false;
    std::optional<Snapshot> last;  // the last registers read, when the gauge is not live now
    double lastAgoS = 0;
};

// The whole screen of a gauge that cannot be trusted now: no value on it is presented as current.
void renderNotLive(std::string& o, const Screen& sc, const View& v, const Colours& c, int retryMs) {
    appendf(o, "hotgauge watch  %s   %sGAUGE NOT LIVE%s\n\n", sc.target.c_str(), c.red, c.off);
    if (!sc.reachable)
        appendf(o, "  %sCANNOT REACH THE GAUGE%s: %s; retrying every %.1f s\n", c.red, c.off, sc.why.c_str(),
                retryMs / 1000.0);
    else
        appendf(o, "  %sTHE GAUGE HAS STOPPED%s: %s\n", c.red, c.off, sc.why.c_str());
    appendf(o, "  no value shown is current: diameter, alarms and cameras are unknown\n");
    if (sc.last) {
        const Snapshot& l = *sc.last;
        const double d = v.f(l, reg::kDiameter);
        appendf(o, "  %slast read %.1f s ago: diameter ", c.dim, sc.lastAgoS);
        if (std::isfinite(d))
            appendf(o, "%.3f mm", d);
        else
            appendf(o, "not valid");
        appendf(o, ", heartbeat %u, sequence %u (NOT current)%s\n", l.r[reg::kHeartbeat], l.r[reg::kSequence],
                c.off);
    }
}

// Band: | = limits, : = warning limits, + = nominal, * = now; < or > when the value is off it.
std::string bandLine(const Setpoints& sp, std::optional<double> d) {
    const int width = 61;
    const double lo = sp.nominal - 2 * sp.minus, hi = sp.nominal + 2 * sp.plus;
    std::string bar(width, ' ');
    auto col = [&](double x) {
        return std::clamp(static_cast<int>(std::lround((x - lo) / (hi - lo) * (width - 1))), 0, width - 1);
    };
    bar[static_cast<size_t>(col(sp.nominal - sp.minus))] = '|';
    bar[static_cast<size_t>(col(sp.nominal + sp.plus))] = '|';
    bar[static_cast<size_t>(col(sp.nominal - sp.warning * sp.minus))] = ':';
    bar[static_cast<size_t>(col(sp.nominal + sp.warning * sp.plus))] = ':';
    bar[static_cast<size_t>(col(sp.nominal))] = '+';
    if (d) bar[static_cast<size_t>(col(*d))] = *d < lo ? '<' : *d > hi ? '>' : '*';
    return "[" + bar + "]";
}

// Trend: one column per sample, rows from +tol (top) to -tol (bottom); a sample above the top
// row is ^ in it, one below the bottom row v in it (off the plotted band, not at its edge).
void renderTrend(std::string& o, const Setpoints& sp, const std::deque<double>& trend) {
    const int rows = 7;
    const int dp = sp.decimals(rows);
    appendf(o, "\n  trend (oldest left; rows from %+.*f to -%.*f mm about nominal; ^ v: beyond them)\n", dp,
            sp.plus, dp, sp.minus);
    const double span = sp.plus + sp.minus;
    for (int row = 0; row < rows; ++row) {
        const double top = sp.nominal + sp.plus - span * row / rows;
        const double bottom = sp.nominal + sp.plus - span * (row + 1) / rows;
        std::string line;
        for (double x : trend) {
            char ch = ' ';
            if (std::isnan(x))
                ch = ' ';
            else if (row == 0 && x > top)
                ch = '^';
            else if (row == rows - 1 && x <= bottom)
                ch = 'v';
            else if (x <= top && x > bottom)
                ch = '*';
            line += ch;
        }
        appendf(o, "  %*.*f | %s\n", dp + 5, dp, top, line.c_str());
    }
}

// " ± 0.04" (registers 20-21, 2 decimals, 3 below 0.01 mm) after the diameter; "" without one (NaN;
// 0 from a gauge of map version 3, whose 20-21 are reserved: no real uncertainty is exactly 0).
std::string sigmaText(double sigmaMm) {
    if (!std::isfinite(sigmaMm) || sigmaMm <= 0) return {};
    char buf[32];
    std::snprintf(buf, sizeof buf, " ± %.*f", sigmaMm < 0.01 ? 3 : 2, sigmaMm);
    return buf;
}

void renderLive(std::string& o, const Screen& sc, const View& v, const std::deque<double>& trend,
                const Colours& c) {
    const Snapshot& s = sc.s;
    const std::uint16_t st = s.r[reg::kStatus];
    const bool valid = st & pipeline::kStatusValid;
    const double d = v.f(s, reg::kDiameter);
    const Setpoints sp = setpointsOf(s, v);
    const std::uint32_t ageMs = v.u(s, reg::kAgeMs);
    appendf(o, "hotgauge watch  %s   product %u   sequence %u   heartbeat %u\n\n", sc.target.c_str(),
            s.r[reg::kProductId], s.r[reg::kSequence], s.r[reg::kHeartbeat]);
    if (!sp.readable()) {
        appendf(o,
                "  %sSETPOINTS NOT READABLE: check word order%s (nominal %g, tolerance -%g / +%g, warning %g "
                "as read "
                "in %s; give --word-order as the gauge's plc.word_order_mode)\n",
                c.red, c.off, sp.nominal, sp.minus, sp.plus, sp.warning, io::wordOrderName(v.order));
    }
    const int dp = sp.readable() ? std::max(3, sp.decimals(7)) : 3;
    const char* alarm = st & pipeline::kStatusUnder     ? "UNDER TOLERANCE"
                        : st & pipeline::kStatusOver    ? "OVER TOLERANCE"
                        : st & pipeline::kStatusWarning ? "WARNING BAND"
                                                        : "none";
    const char* ac = st & (pipeline::kStatusUnder | pipeline::kStatusOver) ? c.red
                     : st & pipeline::kStatusWarning                       ? c.yellow
                                                                           : c.green;
    const std::string sigma = sigmaText(v.f(s, reg::kDiameterSigma));
    if (valid && std::isfinite(d) && sp.readable()) {
        const ValueState vs = sp.stateOf(d);
        const char* vc = vs == ValueState::In ? c.green : vs == ValueState::Warning ? c.yellow : c.red;
        appendf(o, "  diameter   %s%*.*f%s mm%s   deviation %+*.*f mm   value %s%s%s\n", vc, dp + 6, dp, d,
                sigma.c_str(), c.off, dp + 5, dp, v.f(s, reg::kDeviation), vc, valueStateText(vs), c.off);
    } else if (valid && std::isfinite(d)) {
        appendf(o, "  diameter   %*.*f%s mm   (value state unknown: setpoints not readable)\n", dp + 6, dp, d,
                sigma.c_str());
    } else {
        appendf(o, "  diameter   %s%*s mm%s   %sno valid measurement%s%s\n", c.dim, dp + 6, "---", c.off,
                c.dim, c.off, ageMs == kNoMeasurementYet ? " (none published yet)" : "");
    }
    appendf(o, "  alarm      %s%s%s (debounced, as the PLC sees it)%s\n", ac, alarm, c.off,
            sc.latched ? "   latched — acknowledge at the PLC" : "");
    if (sp.readable()) {
        appendf(o, "  nominal    %*.*f mm   tolerance -%.*f / +%.*f mm, warning at %.0f %%\n", dp + 6, dp,
                sp.nominal, dp, sp.minus, dp, sp.plus, 100 * sp.warning);
        appendf(o, "  band       %s\n",
                bandLine(sp, valid && std::isfinite(d) ? std::optional<double>(d) : std::nullopt).c_str());
        renderTrend(o, sp, trend);
    }
    appendf(o, "\n  alarms     under %s%s%s  over %s%s%s  warning %s%s%s   raised %u\n",
            st & pipeline::kStatusUnder ? c.red : c.dim, st & pipeline::kStatusUnder ? "ON" : "off", c.off,
            st & pipeline::kStatusOver ? c.red : c.dim, st & pipeline::kStatusOver ? "ON" : "off", c.off,
            st & pipeline::kStatusWarning ? c.yellow : c.dim, st & pipeline::kStatusWarning ? "ON" : "off",
            c.off, s.r[reg::kAlarmsCounted]);
    appendf(o, "  bar        %s   mean %.3f  min %.3f  max %.3f mm   bars counted %u\n",
            st & pipeline::kStatusBarPresent ? "in view" : "none   ", v.f(s, reg::kBarMean),
            v.f(s, reg::kBarMin), v.f(s, reg::kBarMax), s.r[reg::kBarsCounted]);
    appendf(o,
            "  cameras    left %s%s%s (%u frames, %u dropped, %u reconnects)   right %s%s%s (%u frames, %u "
            "dropped, %u reconnects)\n",
            st & pipeline::kStatusLeftOk ? c.green : c.red, st & pipeline::kStatusLeftOk ? "ok" : "DOWN",
            c.off, v.u(s, reg::kLeftFrames), v.u(s, reg::kLeftDropped), v.u(s, reg::kLeftReconnects),
            st & pipeline::kStatusRightOk ? c.green : c.red, st & pipeline::kStatusRightOk ? "ok" : "DOWN",
            c.off, v.u(s, reg::kRightFrames), v.u(s, reg::kRightDropped), v.u(s, reg::kRightReconnects));
    // Register 9 holds no value when the gauge publishes before its planar branch (map version 3).
    char quality[48] = "";
    if (s.r[reg::kQuality] != pipeline::kNoQuality)
        std::snprintf(quality, sizeof quality, ", registration quality %.1f %%",
                      static_cast<std::int16_t>(s.r[reg::kQuality]) / 10.0);
    appendf(o, "  pipeline   %.1f pairs/s, latency p99 %.1f ms, age %s ms%s%s\n", v.f(s, reg::kPairRate),
            v.f(s, reg::kLatencyP99), ageMs == kNoMeasurementYet ? "-" : std::to_string(ageMs).c_str(),
            quality, st & pipeline::kStatusCalibrated ? "" : "   NO CALIBRATION");
}

// Why a gauge that answers is not live, or "" when it is.
std::string staleness(const Screen& sc, const View& v) {
    const std::uint32_t ageMs = v.u(sc.s, reg::kAgeMs);
    char buf[160];
    if (sc.heartbeatStillMs > kStaleMs) {
        std::snprintf(buf, sizeof buf, "heartbeat (register 8) stuck at %u for %.1f s",
                      sc.s.r[reg::kHeartbeat], sc.heartbeatStillMs / 1000.0);
        return buf;
    }
    // In a wrong word order the age is as garbled as the setpoints (30 ms reads as 1966 s): the
    // screen says so instead, and the heartbeat (one register, no order) judges alone.
    const Setpoints sp = setpointsOf(sc.s, v);
    if (sp.readable() && ageMs != kNoMeasurementYet && ageMs > kStaleMs) {
        std::snprintf(buf, sizeof buf, "the last measurement is %.1f s old (age_ms, registers 10-11)",
                      ageMs / 1000.0);
        return buf;
    }
    return {};
}

// An alarm on while the value itself has been in tolerance for two polls and a second: the
// debounce and the hysteresis let go well within that, a latch does not. (No register says
// whether the gauge latches: this is the evidence the map gives.)
bool judgeLatched(Tracker& t, const Snapshot& s, const View& v, Clock::time_point now) {
    const std::uint16_t st = s.r[reg::kStatus];
    const Setpoints sp = setpointsOf(s, v);
    const double d = v.f(s, reg::kDiameter);
    const bool inside =
        (st & pipeline::kStatusValid) && std::isfinite(d) && sp.readable() && sp.stateOf(d) == ValueState::In;
    if (!(st & kAlarmBits) || !inside) {
        t.latchedPolls = 0;
        return false;
    }
    if (t.latchedPolls++ == 0) t.latchedSince = now;
    return t.latchedPolls >= 2 && now - t.latchedSince >= std::chrono::milliseconds(1000);
}

// One poll: (re)connects when needed and reads the map into sc.s; sc.reachable, or sc.why.
void poll(modbus_t* ctx, bool& connected, Screen& sc) {
    if (!connected) {
        if (modbus_connect(ctx) != 0) {
            sc.why = std::string("connecting: ") + modbus_strerror(errno) +
                     " (is hotgauged running? plc.listen_address?)";
            return;
        }
        connected = true;
    }
    if (std::string err = readAll(ctx, sc.s); !err.empty()) {
        sc.why = err;
        modbus_close(ctx);
        connected = false;
        return;
    }
    sc.reachable = true;
}

struct WatchArgs {
    std::string address = "127.0.0.1:1502", order = "ABCD";
    std::int64_t unit = 1, intervalMs = 500, count = 0, trendLength = 60;
    bool once = false, plain = false, noBell = false;
};

ArgParser makeParser(WatchArgs& a) {
    ArgParser ap(
        "watch", "watch [--address HOST:PORT] [--unit N] [--word-order ABCD] [--interval-ms MS] [--once]",
        "Shows a running gauge as an operator wants to see it: the diameter against the nominal and the\n"
        "tolerance band, a trend, the value's own state beside the debounced alarm, the cameras' health and\n"
        "the bar statistics. It polls the Modbus registers (docs/registers.md) exactly as a PLC does, so it\n"
        "works against any hotgauged it can reach. When the gauge cannot be reached, its heartbeat stops\n"
        "or its last measurement is over 1 s old, the whole screen says GAUGE NOT LIVE and shows no value\n"
        "as current. The terminal bell rings once when an alarm rises. Ctrl-C ends it.",
        "exit codes: 0 ok, 1 the gauge was not live at the last poll (cannot be reached, answers wrongly,\n"
        "heartbeat stopped, measurement over 1 s old), 64 bad command line");
    ap.text("--address", "HOST:PORT", &a.address, "the gauge's Modbus server (default 127.0.0.1:1502)");
    ap.integer("--unit", "N", &a.unit, "Modbus unit id (default 1)", 0, 255);
    ap.text("--word-order", "ABCD|CDAB|BADC|DCBA", &a.order,
            "the gauge's plc.word_order_mode (default ABCD)");
    ap.integer("--interval-ms", "MS", &a.intervalMs, "poll period (default 500)", 10, 60000);
    ap.integer("--trend", "N", &a.trendLength, "trend samples shown (default 60: 30 s at 500 ms)", 1, 200);
    ap.integer("--count", "N", &a.count, "stop after N polls (default: until Ctrl-C)", 0, 1000000000);
    ap.flag("--once", &a.once, "print one plain snapshot and exit (scripts, logs)");
    ap.flag("--plain", &a.plain, "no colours or screen clearing");
    ap.flag("--no-bell", &a.noBell, "do not ring the terminal bell when an alarm rises");
    return ap;
}

// How every screen is drawn, fixed at start.
struct Display {
    View v;
    bool colour = false;  // colours and screen clearing
    int retryMs = 1000;   // the wait after a poll that did not reach the gauge
    std::int64_t trendLength = 60;
    bool bell = true;
};

// What the polls remember of each other.
struct WatchState {
    std::deque<double> trend;
    Tracker tracker;
    std::optional<Snapshot> last;  // the last map read, and when
    Clock::time_point lastAt{};
    bool connected = false;
};

// Whether the gauge is live at this poll: reachable, its heartbeat moving and its measurement
// fresh; sc.why says what is not.
bool judgeLive(Screen& sc, const View& v, Tracker& tracker, Clock::time_point now) {
    if (sc.reachable) {
        sc.heartbeatStillMs = tracker.heartbeatStillMs(sc.s.r[reg::kHeartbeat], now);
        sc.why = staleness(sc, v);
    } else {
        tracker.haveHeartbeat = false;  // a gauge that is back starts a fresh judgement
    }
    return sc.reachable && sc.why.empty();
}

// One poll's screen: the trend, the bell when an alarm rises, the live or the not-live view.
std::string pollScreen(Screen& sc, bool live, const Display& d, Clock::time_point now, WatchState& w) {
    const View& v = d.v;
    const Colours c(d.colour);
    std::string o;
    if (d.colour) o += "\033[H\033[2J";
    const std::uint16_t st = sc.s.r[reg::kStatus];
    w.trend.push_back(live && (st & pipeline::kStatusValid) ? v.f(sc.s, reg::kDiameter) : std::nan(""));
    while (static_cast<std::int64_t>(w.trend.size()) > d.trendLength) w.trend.pop_front();
    if (live) {
        sc.latched = judgeLatched(w.tracker, sc.s, v, now);
        const std::uint16_t alarms = st & kAlarmBits;
        if (d.bell && w.tracker.haveAlarms && (alarms & ~w.tracker.alarmBits)) o += '\a';  // once per rise
        w.tracker.alarmBits = alarms;
        w.tracker.haveAlarms = true;
        renderLive(o, sc, v, w.trend, c);
    } else {
        if (sc.reachable)
            sc.last = sc.s;
        else if (w.last)
            sc.last = w.last;
        if (sc.last)
            sc.lastAgoS = std::chrono::duration<double>(now - (sc.reachable ? now : w.lastAt)).count();
        renderNotLive(o, sc, v, c, d.retryMs);
        w.tracker.haveAlarms = false;
        w.tracker.latchedPolls = 0;
    }
    if (sc.reachable) {
        w.last = sc.s;
        w.lastAt = now;
    }
    return o;
}

}  // namespace

int runWatch(const std::vector<std::string>& args) {
    WatchArgs a;
    ArgParser ap = makeParser(a);
    if (const int rc = ap.parse(args); rc >= 0) return rc;
    Display d;
    if (const auto o = io::parseWordOrder(a.order))
        d.v.order = *o;
    else
        return ap.fail(kExitUsage, "--word-order must be ABCD, CDAB, BADC or DCBA, not '" + a.order + "'");
    const auto colon = a.address.rfind(':');
    if (colon == std::string::npos || colon == 0)
        return ap.fail(kExitUsage, "--address must be HOST:PORT, not '" + a.address + "'");
    const std::string host = a.address.substr(0, colon);
    const int port = std::atoi(a.address.c_str() + colon + 1);
    if (a.once) a.count = 1, a.plain = true;
    d.colour = !a.plain && isatty(fileno(stdout));
    d.retryMs = static_cast<int>(std::max<std::int64_t>(a.intervalMs, 1000));
    d.trendLength = a.trendLength;
    d.bell = !a.noBell;

    modbus_t* ctx = modbus_new_tcp(host.c_str(), port);
    if (!ctx) return ap.fail(kExitFailure, "cannot make a Modbus client for " + a.address);
    modbus_set_slave(ctx, static_cast<int>(a.unit));
    // Under a second: a gauge that takes longer to answer is not live either.
    modbus_set_response_timeout(ctx, 0, 900000);
    std::signal(SIGINT, onSignal);
    std::signal(SIGTERM, onSignal);
    WatchState w;
    bool live = false, lastReachable = false;
    std::string lastWhy = "not polled";
    for (std::int64_t n = 0; !gStop && (a.count == 0 || n < a.count); ++n) {
        Screen sc;
        sc.target = a.address;
        poll(ctx, w.connected, sc);
        const Clock::time_point now = Clock::now();
        live = judgeLive(sc, d.v, w.tracker, now);
        lastWhy = sc.why;
        lastReachable = sc.reachable;
        const std::string o = pollScreen(sc, live, d, now, w);
        std::fwrite(o.data(), 1, o.size(), stdout);
        std::fflush(stdout);
        if (a.count == 0 || n + 1 < a.count) {
            const std::int64_t waitMs = sc.reachable ? a.intervalMs : d.retryMs;
            std::this_thread::sleep_for(std::chrono::milliseconds(waitMs));
        }
    }
    modbus_close(ctx);
    modbus_free(ctx);
    if (live) return kExitOk;
    if (!lastReachable)
        return ap.fail(kExitFailure, "cannot reach the gauge at " + a.address + ": " + lastWhy);
    return ap.fail(kExitFailure, "the gauge at " + a.address + " is not live: " + lastWhy);
}

}  // namespace hotgauge::tools
