// Third-party clients against our server: mbpoll (libmodbus inside) and a pymodbus script read, write,
// decode every word order and get the exceptions they should.
#include <gtest/gtest.h>

#include <atomic>
#include <sstream>

#include "io/modbus_server.h"
#include "io/modbus_words.h"
#include "tests/modbus/raw_client.h"
#include "tests/support/pymodbus.h"

namespace hotgauge::io {
namespace {

// 120 registers: 0..7 hold 123456.0f in ABCD, CDAB, BADC, DCBA; 8.. hold 500 + address; 100..109 are
// writable setpoints and the handler refuses values over 1000 (exception 3), as the setpoint checks will.
class ModbusThirdParty : public ::testing::Test {
  protected:
    RegisterTable table{120};
    ModbusServer server{table, options()};
    std::atomic<int> accepted{0};

    static ModbusServerOptions options() {
        ModbusServerOptions o;
        o.port = 0;
        o.unitId = 17;
        return o;
    }
    void SetUp() override {
        std::vector<uint16_t> w(120);
        for (uint16_t i = 8; i < 120; ++i) w[i] = static_cast<uint16_t>(500 + i);
        const WordOrder orders[] = {WordOrder::ABCD, WordOrder::CDAB, WordOrder::BADC, WordOrder::DCBA};
        for (int k = 0; k < 4; ++k) encodeFloat32(123456.0f, orders[k], &w[2 * k]);
        table.update(0, w);
        table.setWritable(100, 10, [this](uint16_t start, std::span<const uint16_t> words) -> uint8_t {
            for (uint16_t v : words)
                if (v > 1000) return 3;
            table.update(start, words);
            ++accepted;
            return 0;
        });
        ASSERT_EQ(server.start(), "");
    }
    std::string mbpoll(const std::string& args) {
        return "mbpoll -m tcp -p " + std::to_string(server.boundPort()) + " -a 17 -o 5 " + args;
    }
    std::vector<uint16_t> words(uint16_t start, uint16_t n) {
        std::vector<uint16_t> w(n);
        EXPECT_TRUE(table.read(start, w));
        return w;
    }
};

// mbpoll's result lines: "[ref]: <tab>value", a word over 32767 followed by its signed reading "(-3769)".
// Parsed by hand: std::regex trips GCC 12's -Wmaybe-uninitialized under the sanitizers.
std::vector<std::pair<int, std::string>> mbpollValues(const std::string& out) {
    std::vector<std::pair<int, std::string>> v;
    std::istringstream in(out);
    for (std::string l; std::getline(in, l);) {
        const size_t close = l.find("]:");
        if (l.empty() || l[0] != '[' || close == std::string::npos || close < 2) continue;
        const std::string ref = l.substr(1, close - 1);
        if (ref.find_first_not_of("0123456789") != std::string::npos) continue;
        std::istringstream rest(l.substr(close + 2));
        std::string value;
        if (rest >> value) v.emplace_back(std::stoi(ref), value);
    }
    return v;
}

TEST_F(ModbusThirdParty, MbpollReadsHoldingAndInputRegisters) {
    // mbpoll counts references from 1 (-r 9 is address 8) unless -0 is given.
    auto r = testing::run(mbpoll("-r 9 -c 3 -t 4 -1 127.0.0.1"));
    ASSERT_EQ(r.exitCode, 0) << r.output;
    EXPECT_EQ(mbpollValues(r.output),
              (std::vector<std::pair<int, std::string>>{{9, "508"}, {10, "509"}, {11, "510"}}));
    r = testing::run(mbpoll("-0 -r 0 -c 2 -t 3:hex -1 127.0.0.1"));
    ASSERT_EQ(r.exitCode, 0) << r.output;
    EXPECT_EQ(mbpollValues(r.output),
              (std::vector<std::pair<int, std::string>>{{0, "0x47F1"}, {1, "0x2000"}}));
    // The most one read may ask for.
    r = testing::run(mbpoll("-0 -r 0 -c 120 -t 4 -1 127.0.0.1"));
    ASSERT_EQ(r.exitCode, 0) << r.output;
    const auto all = mbpollValues(r.output);
    ASSERT_EQ(all.size(), 120u) << r.output;
    EXPECT_EQ(all[4], (std::pair<int, std::string>{4, "61767"}));  // 0xF147: BADC's first word
    EXPECT_EQ(all[119], (std::pair<int, std::string>{119, "619"}));
}

TEST_F(ModbusThirdParty, MbpollDecodesFloatsInTheWordOrdersItKnows) {
    // -B: big-endian words (ABCD); without it mbpoll takes the low word first (CDAB).
    auto r = testing::run(mbpoll("-r 1 -c 1 -t 4:float -B -1 127.0.0.1"));
    ASSERT_EQ(r.exitCode, 0) << r.output;
    EXPECT_EQ(mbpollValues(r.output), (std::vector<std::pair<int, std::string>>{{1, "123456"}}));
    r = testing::run(mbpoll("-r 3 -c 1 -t 3:float -1 127.0.0.1"));
    ASSERT_EQ(r.exitCode, 0) << r.output;
    EXPECT_EQ(mbpollValues(r.output), (std::vector<std::pair<int, std::string>>{{3, "123456"}}));
}

TEST_F(ModbusThirdParty, MbpollWritesAndGetsExceptions) {
    auto r = testing::run(mbpoll("-r 101 -t 4 127.0.0.1 5 6 7"));
    ASSERT_EQ(r.exitCode, 0) << r.output;
    EXPECT_NE(r.output.find("Written 3 references"), std::string::npos) << r.output;
    EXPECT_EQ(words(100, 3), (std::vector<uint16_t>{5, 6, 7}));
    // Refused by the handler: illegal data value, nothing applied.
    r = testing::run(mbpoll("-r 101 -t 4 127.0.0.1 9 2000"));
    EXPECT_NE(r.exitCode, 0);
    EXPECT_NE(r.output.find("Illegal data value"), std::string::npos) << r.output;
    EXPECT_EQ(words(100, 3), (std::vector<uint16_t>{5, 6, 7}));
    // A measurement register and past the table: illegal data address.
    r = testing::run(mbpoll("-r 1 -t 4 127.0.0.1 1"));
    EXPECT_NE(r.exitCode, 0);
    EXPECT_NE(r.output.find("Illegal data address"), std::string::npos) << r.output;
    r = testing::run(mbpoll("-r 115 -c 10 -t 3 -1 127.0.0.1"));
    EXPECT_NE(r.exitCode, 0);
    EXPECT_NE(r.output.find("Illegal data address"), std::string::npos) << r.output;
    EXPECT_EQ(accepted.load(), 1);
    EXPECT_EQ(words(0, 1)[0], 0x47F1);
}

TEST_F(ModbusThirdParty, PymodbusReadsWritesAndDecodesEveryWordOrder) {
    const auto r = testing::run(testsupport::pymodbusClientCommand(
        server.boundPort(), 17,
        "hr:8:3 ir:117:3 f32:0:ABCD f32:2:CDAB f32:4:BADC f32:6:DCBA"
        " w16:100:11,12 w6:109:999 hr:100:2 w16:100:1,1001 w6:109:4000 hr:100:2"
        " hr:118:5 ir:120:1 w16:0:1 w6:50:1 hr:109:1"));
    ASSERT_EQ(r.exitCode, 0) << r.output;
    EXPECT_EQ(r.output,
              "hr 8 508 509 510\n"
              "ir 117 617 618 619\n"
              "f32 0 ABCD 123456.0\n"
              "f32 2 CDAB 123456.0\n"
              "f32 4 BADC 123456.0\n"
              "f32 6 DCBA 123456.0\n"
              "w16 100 ok\n"
              "w6 109 ok\n"
              "hr 100 11 12\n"
              "w16 100 exception 3\n"
              "w6 109 exception 3\n"
              "hr 100 11 12\n"
              "hr 118 exception 2\n"
              "ir 120 exception 2\n"
              "w16 0 exception 2\n"
              "w6 50 exception 2\n"
              "hr 109 999\n");
    EXPECT_EQ(accepted.load(), 2);
    const ModbusServerStats s = server.stats();
    EXPECT_EQ(s.malformed, 0);
    EXPECT_EQ(s.exceptions, 6);
}

TEST_F(ModbusThirdParty, UnitIdFFIsAnsweredAsOurOwn) {
    // The TCP guide's non-significant unit id (§4.4.2), as many PLCs send it: both clients get the words.
    const auto py = testing::run(testsupport::pymodbusClientCommand(server.boundPort(), 255, "hr:8:2"));
    ASSERT_EQ(py.exitCode, 0) << py.output;
    EXPECT_EQ(py.output, "hr 8 508 509\n");
    const auto mb = testing::run("mbpoll -m tcp -p " + std::to_string(server.boundPort()) +
                                 " -a 255 -o 5 -r 9 -c 2 -t 4 -1 127.0.0.1");
    ASSERT_EQ(mb.exitCode, 0) << mb.output;
    EXPECT_EQ(mbpollValues(mb.output), (std::vector<std::pair<int, std::string>>{{9, "508"}, {10, "509"}}));
    EXPECT_EQ(server.stats().wrongUnit, 0);
}

TEST_F(ModbusThirdParty, OtherUnitIdsAreNotAnswered) {
    // pymodbus with unit 1 while we are 17: no answer, so it times out (5 s) and reports an error.
    const auto r = testing::run(testsupport::pymodbusClientCommand(server.boundPort(), 1, "hr:8:1"));
    EXPECT_EQ(r.output.find("hr 8 508"), std::string::npos) << r.output;
    EXPECT_TRUE(testing::waitUntil([&] { return server.stats().wrongUnit >= 1; }));
    EXPECT_EQ(server.stats().requests, 0);
}

}  // namespace
}  // namespace hotgauge::io
