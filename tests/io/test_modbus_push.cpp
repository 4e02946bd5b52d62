// Client push mode: the PLC's holding registers get the block (our server, a pymodbus server), the PLC going
// away is logged once and seen in reachable(), its return is logged once and the block written again.
#include <gtest/gtest.h>
#include <spdlog/sinks/ringbuffer_sink.h>

#include <algorithm>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "io/log.h"
#include "io/modbus_client.h"
#include "io/modbus_server.h"
#include "tests/modbus/raw_client.h"
#include "tests/support/files.h"
#include "tests/support/pymodbus.h"

namespace hotgauge::io {
namespace {

// Every "modbus" log line of this process (each test case is its own process under ctest).
std::shared_ptr<spdlog::sinks::ringbuffer_sink_mt> captureLog() {
    auto sink = std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(1000);
    sink->set_pattern("%l %v");
    moduleLogger("modbus")->sinks().push_back(sink);
    return sink;
}

int countLines(const std::shared_ptr<spdlog::sinks::ringbuffer_sink_mt>& sink, const std::string& needle) {
    const auto lines = sink->last_formatted();
    return static_cast<int>(std::count_if(lines.begin(), lines.end(), [&](const std::string& l) {
        return l.find(needle) != std::string::npos;
    }));
}

std::vector<uint16_t> sourceBlock(uint16_t seed) {
    std::vector<uint16_t> w(20);
    for (uint16_t i = 0; i < 20; ++i) w[i] = static_cast<uint16_t>(seed * 100 + i);
    return w;
}

ModbusPushOptions pushOptions(int port, uint16_t target) {
    ModbusPushOptions o;
    o.host = "127.0.0.1";
    o.port = port;
    o.sourceStart = 5;
    o.count = 20;
    o.targetStart = target;
    o.periodMs = 20;
    o.reconnectMinMs = 50;
    o.reconnectMaxMs = 400;
    return o;
}

// A PLC stand-in on our own server: holding registers 40..59 writable.
struct OurPlc {
    RegisterTable table{100};
    std::unique_ptr<ModbusServer> server;
    std::string start(int port) {
        table.setWritable(40, 20, [this](uint16_t s, std::span<const uint16_t> w) -> uint8_t {
            table.update(s, w);
            return 0;
        });
        ModbusServerOptions o;
        o.port = port;
        server = std::make_unique<ModbusServer>(table, o);
        return server->start();
    }
    std::vector<uint16_t> block() {
        std::vector<uint16_t> w(20);
        EXPECT_TRUE(table.read(40, w));
        return w;
    }
};

TEST(ModbusPush, WritesOurServerAndSurvivesItGoingAway) {
    auto log = captureLog();
    RegisterTable source(40);
    source.update(5, sourceBlock(1));
    auto plc = std::make_unique<OurPlc>();
    ASSERT_EQ(plc->start(0), "");
    const int port = plc->server->boundPort();

    ModbusPusher pusher(source, pushOptions(port, 40));
    EXPECT_FALSE(pusher.reachable());
    pusher.start();
    ASSERT_TRUE(testing::waitUntil([&] { return plc->block() == sourceBlock(1); }));
    // The PLC applies a write before it answers: reachable() follows the answer.
    EXPECT_TRUE(testing::waitUntil([&] { return pusher.reachable(); }));
    source.update(5, sourceBlock(2));
    ASSERT_TRUE(testing::waitUntil([&] { return plc->block() == sourceBlock(2); }));
    EXPECT_EQ(pusher.failures(), 0);

    // The PLC goes away: the next write fails, reconnects are refused, one line says so.
    plc.reset();
    ASSERT_TRUE(testing::waitUntil([&] { return !pusher.reachable() && pusher.failures() >= 4; }));
    EXPECT_EQ(countLines(log, "unreachable"), 1);
    EXPECT_EQ(countLines(log, "reachable again"), 0);

    // Back on the same port (a fresh PLC: all zero): written again, and one line says so.
    plc = std::make_unique<OurPlc>();
    ASSERT_EQ(plc->start(port), "");
    const int64_t writesBefore = pusher.writes();
    ASSERT_TRUE(testing::waitUntil([&] { return plc->block() == sourceBlock(2); }));
    ASSERT_TRUE(testing::waitUntil([&] { return pusher.reachable() && pusher.writes() > writesBefore; }));
    EXPECT_EQ(countLines(log, "reachable again"), 1);
    EXPECT_EQ(countLines(log, "unreachable"), 1);
    pusher.stop();
    EXPECT_FALSE(pusher.reachable());
}

TEST(ModbusPush, RefusedWritesAreCountedAndLoggedOnce) {
    auto log = captureLog();
    RegisterTable source(40);
    source.update(5, sourceBlock(3));
    OurPlc plc;
    ASSERT_EQ(plc.start(0), "");
    // Target 0..19: read-only on that PLC, so every write gets exception 2.
    ModbusPusher pusher(source, pushOptions(plc.server->boundPort(), 0));
    pusher.start();
    ASSERT_TRUE(testing::waitUntil([&] { return pusher.failures() >= 5; }));
    EXPECT_TRUE(pusher.reachable());  // it is there, it says no
    EXPECT_EQ(pusher.writes(), 0);
    EXPECT_EQ(countLines(log, "refuses the write to registers 0+20: exception 2"), 1);
    EXPECT_EQ(countLines(log, "unreachable"), 0);
    pusher.stop();
    // Every refusal counted on both sides (the last may have been answered as stop() cut the wait short).
    const int64_t refused = plc.server->stats().exceptions;
    EXPECT_GE(refused, pusher.failures());
    EXPECT_LE(refused, pusher.failures() + 1);
}

TEST(ModbusPush, MoreThan123RegistersGoAsSeveralWrites) {
    RegisterTable source(300);
    std::vector<uint16_t> big(250);
    for (uint16_t i = 0; i < 250; ++i) big[i] = static_cast<uint16_t>(7000 + i);
    source.update(10, big);
    RegisterTable plcTable(300);
    plcTable.setWritable(0, 300, [&](uint16_t s, std::span<const uint16_t> w) -> uint8_t {
        plcTable.update(s, w);
        return 0;
    });
    ModbusServerOptions so;
    so.port = 0;
    ModbusServer plc(plcTable, so);
    ASSERT_EQ(plc.start(), "");
    ModbusPushOptions o = pushOptions(plc.boundPort(), 20);
    o.sourceStart = 10;
    o.count = 250;
    ModbusPusher pusher(source, o);
    pusher.start();
    ASSERT_TRUE(testing::waitUntil([&] {
        std::vector<uint16_t> w(250);
        return plcTable.read(20, w) && w == big;
    }));
    pusher.stop();
    // 123 + 123 + 4 registers per block (a block cut short by stop() may have sent one or two of them).
    const int64_t requests = plc.stats().requests;
    EXPECT_GE(requests, 3 * pusher.writes());
    EXPECT_LE(requests, 3 * pusher.writes() + 2);
}

// The holding registers from `start` of the pymodbus PLC stand-in on `port`.
std::optional<std::vector<uint16_t>> plcBlock(int port, uint16_t start) {
    testing::RawClient c(port);
    return c.readRegisters(3, start, 20);
}

TEST(ModbusPush, WritesAPymodbusServerAndWritesAgainAfterItsRestart) {
    auto log = captureLog();
    RegisterTable source(40);
    source.update(5, sourceBlock(4));
    const std::string dir = testsupport::freshTempDir("modbus_push");
    std::optional<testsupport::PymodbusServer> plc(std::in_place, dir);
    const int port = plc->port();
    ASSERT_NE(port, 0) << plc->errors();
    ModbusPusher pusher(source, pushOptions(port, 100));
    pusher.start();
    ASSERT_TRUE(testing::waitUntil([&] { return plcBlock(port, 100) == sourceBlock(4); }));
    EXPECT_TRUE(testing::waitUntil([&] { return pusher.reachable(); }));

    plc->kill();
    ASSERT_TRUE(testing::waitUntil([&] { return !pusher.reachable() && pusher.failures() >= 3; }));
    EXPECT_EQ(countLines(log, "unreachable"), 1);

    plc.emplace(dir, port);
    ASSERT_NE(plc->port(), 0) << plc->errors();
    ASSERT_TRUE(testing::waitUntil([&] { return plcBlock(port, 100) == sourceBlock(4); }));
    ASSERT_TRUE(testing::waitUntil([&] { return pusher.reachable(); }));
    EXPECT_EQ(countLines(log, "reachable again"), 1);
    EXPECT_EQ(countLines(log, "unreachable"), 1);
}

}  // namespace
}  // namespace hotgauge::io
