// The server's connection bookkeeping under storms: who gives way at the client cap, and what the log
// says (a summary at info, a few lines a second at most from any repeated cause).
#include <gtest/gtest.h>
#include <spdlog/sinks/ringbuffer_sink.h>

#include <algorithm>
#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include "io/log.h"
#include "io/modbus_server.h"
#include "tests/modbus/raw_client.h"

namespace hotgauge::io {
namespace {

using testing::RawClient;

constexpr uint16_t kConnectionRegisters = 16;

// Everything the "modbus" logger says while it lives, with its level.
class ModbusLog {
  public:
    explicit ModbusLog(spdlog::level::level_enum level)
        : sink_(std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(100000)),
          logger_(moduleLogger("modbus")) {
        logger_->sinks().push_back(sink_);
        logger_->set_level(level);
    }
    ~ModbusLog() {
        auto& sinks = logger_->sinks();
        sinks.erase(std::remove(sinks.begin(), sinks.end(), sink_), sinks.end());
    }
    ModbusLog(const ModbusLog&) = delete;
    ModbusLog& operator=(const ModbusLog&) = delete;
    struct Line {
        spdlog::level::level_enum level;
        std::string text;
    };
    [[nodiscard]] std::vector<Line> lines() const {
        std::vector<Line> out;
        for (const auto& m : sink_->last_raw())
            out.push_back({m.level, std::string(m.payload.data(), m.payload.size())});
        return out;
    }

  private:
    std::shared_ptr<spdlog::sinks::ringbuffer_sink_mt> sink_;
    std::shared_ptr<spdlog::logger> logger_;
};

// The leading number of "N Modbus connections in the last ..." and the M of "..., M closed at the cap".
bool parseSummary(const std::string& t, long& connections, long& closedAtCap) {
    const auto in = t.find(" Modbus connection");
    const auto cap = t.find(" closed at the cap");
    if (in == std::string::npos || cap == std::string::npos) return false;
    connections = std::stol(t.substr(0, in));
    const auto comma = t.rfind(", ", cap);
    closedAtCap = std::stol(t.substr(comma + 2, cap - comma - 2));
    return true;
}

TEST(ModbusConnections, ClientsAwaitingTheirFirstRequestOutlastOlderIdleOnes) {
    RegisterTable table(kConnectionRegisters);
    ModbusServerOptions o;
    o.port = 0;
    o.maxClients = 8;
    o.firstRequestGraceMs = 1500;  // long, so a loaded machine keeps the slow starters within it
    ModbusServer server(table, o);
    ASSERT_EQ(server.start(), "");
    // Four clients that read once and then stay idle past the grace.
    std::vector<RawClient> idle;
    for (int i = 0; i < 4; ++i) {
        idle.emplace_back(server.boundPort());
        ASSERT_TRUE(idle.back().readRegisters(3, 0, 2));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2 * o.firstRequestGraceMs));
    // Four slow starters: connected, the first request not sent yet, the grace not over.
    ModbusServer* s = &server;
    std::vector<RawClient> slow;
    for (int i = 0; i < 4; ++i) {
        slow.emplace_back(s->boundPort());
        ASSERT_TRUE(testing::waitUntil([&] { return s->stats().accepted == 4 + i + 1; }));
    }
    // At the cap: each newcomer makes one idle client give way, never a slow starter.
    std::vector<RawClient> newcomers;
    for (int i = 0; i < 4; ++i) {
        newcomers.emplace_back(s->boundPort());
        ASSERT_TRUE(testing::waitUntil([&] { return s->stats().evicted == i + 1; }));
    }
    for (auto& c : idle) EXPECT_TRUE(c.closedByPeer(5000)) << "an idle client was kept";
    for (auto& c : slow) EXPECT_TRUE(c.readRegisters(3, 0, 2)) << "a slow starter was evicted";
    EXPECT_EQ(server.stats().clientsNow, 8);
}

TEST(ModbusConnections, ASilentClientPastItsGraceGivesWayFirst) {
    RegisterTable table(kConnectionRegisters);
    ModbusServerOptions o;
    o.port = 0;
    o.maxClients = 3;
    o.firstRequestGraceMs = 200;
    ModbusServer server(table, o);
    ASSERT_EQ(server.start(), "");
    RawClient silent(server.boundPort());
    std::vector<RawClient> idle(2);
    for (auto& c : idle) {
        c.connectTo(server.boundPort());
        ASSERT_TRUE(c.readRegisters(3, 0, 2));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2 * o.firstRequestGraceMs));
    RawClient newcomer(server.boundPort());
    EXPECT_TRUE(silent.closedByPeer(5000));
    for (auto& c : idle) EXPECT_TRUE(c.readRegisters(3, 0, 2));
    EXPECT_TRUE(newcomer.readRegisters(3, 0, 2));
}

TEST(ModbusConnections, AStormIsSummarisedNotLoggedPerConnection) {
    RegisterTable table(kConnectionRegisters);
    ModbusServerOptions o;
    o.port = 0;
    o.maxClients = 16;
    o.connectionSummaryMs = 500;
    ModbusLog log(spdlog::level::debug);
    ModbusServer server(table, o);
    ASSERT_EQ(server.start(), "");
    // 600 connections, bounded: every other one reads once, the rest stay open and pile up at the cap.
    constexpr int kStorm = 600;
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<RawClient> held;
    for (int i = 0; i < kStorm; ++i) {
        RawClient c(server.boundPort());
        ASSERT_TRUE(c.connected()) << i;
        if (i % 2 == 0)
            (void)c.readRegisters(3, 0, 2);
        else
            held.push_back(std::move(c));
        if (held.size() > 40) held.erase(held.begin());
    }
    ASSERT_TRUE(testing::waitUntil([&] { return server.stats().accepted == kStorm; }));
    // The summaries account for every connection and every eviction.
    long connections = 0, closedAtCap = 0;
    ASSERT_TRUE(testing::waitUntil([&] {
        connections = closedAtCap = 0;
        for (const auto& l : log.lines()) {
            long n = 0, m = 0;
            if (l.level == spdlog::level::info && parseSummary(l.text, n, m))
                connections += n, closedAtCap += m;
        }
        return connections == kStorm;
    }));
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_EQ(closedAtCap, server.stats().evicted);
    EXPECT_GT(server.stats().evicted, 0);
    // At info: the start line and the summaries, one per period at most.
    int info = 0, connectedLines = 0, evictedLines = 0;
    for (const auto& l : log.lines()) {
        if (l.level >= spdlog::level::info) ++info;
        connectedLines += l.text.find(" connected (") != std::string::npos;
        evictedLines += l.text.find("to make room for a new client") != std::string::npos;
    }
    EXPECT_LE(info, 2 + static_cast<int>(seconds * 1000 / o.connectionSummaryMs)) << seconds << " s";
    // At debug: a few lines a second per cause, not one per connection.
    const int perCause = 3 * (static_cast<int>(seconds) + 2);
    EXPECT_LE(connectedLines, perCause) << seconds << " s";
    EXPECT_LE(evictedLines, perCause) << seconds << " s";
    EXPECT_GT(connectedLines, 0);
}

}  // namespace
}  // namespace hotgauge::io
