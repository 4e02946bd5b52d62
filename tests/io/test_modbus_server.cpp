// The request handler's exact bytes (framing, function codes, exceptions) and the server over real sockets:
// start-up errors, buffering, malformed frames closing only their connection, atomic block updates.
#include <gtest/gtest.h>
#include <spdlog/sinks/ringbuffer_sink.h>

#include <algorithm>
#include <atomic>
#include <mutex>
#include <thread>

#include "io/log.h"
#include "io/modbus_request.h"
#include "io/modbus_server.h"
#include "tests/modbus/raw_client.h"

namespace hotgauge::io {
namespace {

using modbus::Frame;
using modbus::handleFrame;
using testing::Bytes;
using testing::frame;
using testing::readPdu;
using testing::writeMultiplePdu;

// A table of 40 registers holding 1000 + address, 10..13 writable; the handler refuses 0xDEAD (exception 3).
struct Fixture {
    RegisterTable table{40};
    std::vector<std::pair<uint16_t, std::vector<uint16_t>>> writes;
    Fixture() {
        std::vector<uint16_t> w(40);
        for (uint16_t i = 0; i < 40; ++i) w[i] = static_cast<uint16_t>(1000 + i);
        table.update(0, w);
        table.setWritable(10, 4, [this](uint16_t start, std::span<const uint16_t> words) -> uint8_t {
            for (uint16_t v : words)
                if (v == 0xDEAD) return 3;
            writes.emplace_back(start, std::vector<uint16_t>(words.begin(), words.end()));
            table.update(start, words);
            return 0;
        });
    }
    // One frame through the handler: its outcome and the response bytes.
    std::pair<modbus::FrameOutcome, Bytes> handle(const Bytes& in, uint8_t unit = 1) {
        Bytes out;
        const auto r = handleFrame(in, table, unit, out);
        return {r, out};
    }
};

Bytes exceptionFrame(uint16_t tid, uint8_t fc, uint8_t code) {
    return {static_cast<uint8_t>(tid >> 8),
            static_cast<uint8_t>(tid),
            0,
            0,
            0,
            3,
            1,
            static_cast<uint8_t>(fc | 0x80),
            code};
}

TEST(ModbusRequest, ReadHoldingAndInputGiveTheSameWords) {
    Fixture f;
    for (uint8_t fc : {uint8_t{3}, uint8_t{4}}) {
        auto [r, out] = f.handle(frame(0x1234, 1, readPdu(fc, 2, 3)));
        EXPECT_EQ(r.frame, Frame::Answered);
        EXPECT_EQ(r.consumed, 12u);
        EXPECT_EQ(r.exception, 0);
        // tid, protocol 0, length 1 + 2 + 6, unit, fc, byte count 6, 1002, 1003, 1004.
        EXPECT_EQ(out, (Bytes{0x12, 0x34, 0, 0, 0, 9, 1, fc, 6, 0x03, 0xEA, 0x03, 0xEB, 0x03, 0xEC}));
    }
}

TEST(ModbusRequest, ReadExceptions) {
    Fixture f;
    RegisterTable big(200);
    Bytes out;
    // 125 registers is the most one read may ask for (spec §6.3), 126 is exception 03, 0 too.
    EXPECT_EQ(handleFrame(frame(1, 1, readPdu(3, 0, 125)), big, 1, out).exception, 0);
    EXPECT_EQ(out.size(), 9u + 250u);
    EXPECT_EQ(f.handle(frame(2, 1, readPdu(3, 0, 126))).second, exceptionFrame(2, 3, 3));
    EXPECT_EQ(f.handle(frame(3, 1, readPdu(4, 0, 0))).second, exceptionFrame(3, 4, 3));
    // The last register is readable, one past it is exception 02, and so is a range crossing the end.
    EXPECT_EQ(f.handle(frame(4, 1, readPdu(3, 39, 1))).first.exception, 0);
    EXPECT_EQ(f.handle(frame(5, 1, readPdu(3, 40, 1))).second, exceptionFrame(5, 3, 2));
    EXPECT_EQ(f.handle(frame(6, 1, readPdu(4, 30, 20))).second, exceptionFrame(6, 4, 2));
    EXPECT_EQ(f.handle(frame(7, 1, readPdu(3, 0xFFFF, 2))).second, exceptionFrame(7, 3, 2));
    // Function codes we do not serve (coils, discrete inputs, FC 23, a code with the exception bit): 01.
    for (uint8_t fc :
         {uint8_t{1}, uint8_t{2}, uint8_t{5}, uint8_t{15}, uint8_t{23}, uint8_t{0x83}, uint8_t{0}}) {
        auto [r, out2] = f.handle(frame(8, 1, readPdu(fc, 0, 1)));
        EXPECT_EQ(r.frame, Frame::Answered) << int(fc);
        EXPECT_EQ(out2, exceptionFrame(8, fc, 1)) << int(fc);
    }
    // An unknown function code is answered whatever its size (we cannot know its format).
    EXPECT_EQ(f.handle(frame(9, 1, Bytes{0x2B, 0x0E, 0x01, 0x00})).second, exceptionFrame(9, 0x2B, 1));
}

TEST(ModbusRequest, WritesOnlyWhereWritableAndAsTheHandlerSays) {
    Fixture f;
    // FC 06 to a writable register: applied, the request echoed.
    const Bytes w6 = frame(1, 1, Bytes{0x06, 0x00, 0x0B, 0x12, 0x34});
    EXPECT_EQ(f.handle(w6).second, w6);
    uint16_t v[1];
    ASSERT_TRUE(f.table.read(11, v));
    EXPECT_EQ(v[0], 0x1234);
    // FC 06 refused by the handler: exception 03, not applied.
    EXPECT_EQ(f.handle(frame(2, 1, Bytes{0x06, 0x00, 0x0B, 0xDE, 0xAD})).second, exceptionFrame(2, 6, 3));
    ASSERT_TRUE(f.table.read(11, v));
    EXPECT_EQ(v[0], 0x1234);
    // FC 06 to a read-only register (a measurement) and past the table: exception 02.
    EXPECT_EQ(f.handle(frame(3, 1, Bytes{0x06, 0x00, 0x00, 0x00, 0x01})).second, exceptionFrame(3, 6, 2));
    EXPECT_EQ(f.handle(frame(4, 1, Bytes{0x06, 0x01, 0x00, 0x00, 0x01})).second, exceptionFrame(4, 6, 2));
    // FC 16 inside the range: the handler gets the whole write at once; the response is fc, start, quantity.
    EXPECT_EQ(f.handle(frame(5, 1, writeMultiplePdu(10, {1, 2, 3, 4}))).second,
              (Bytes{0, 5, 0, 0, 0, 6, 1, 0x10, 0, 10, 0, 4}));
    ASSERT_EQ(f.writes.size(), 2u);
    EXPECT_EQ(f.writes[1].first, 10);
    EXPECT_EQ(f.writes[1].second, (std::vector<uint16_t>{1, 2, 3, 4}));
    // One bad value refuses the whole write.
    EXPECT_EQ(f.handle(frame(6, 1, writeMultiplePdu(10, {7, 0xDEAD}))).second, exceptionFrame(6, 0x10, 3));
    uint16_t four[4];
    ASSERT_TRUE(f.table.read(10, four));
    EXPECT_EQ(four[0], 1);
    // Crossing out of the writable range (13..14) or inside the measurements: 02, nothing applied.
    EXPECT_EQ(f.handle(frame(7, 1, writeMultiplePdu(13, {9, 9}))).second, exceptionFrame(7, 0x10, 2));
    EXPECT_EQ(f.handle(frame(8, 1, writeMultiplePdu(0, {9}))).second, exceptionFrame(8, 0x10, 2));
    EXPECT_EQ(f.writes.size(), 2u);
    // Quantity 0, 124 (over 123, spec §6.12; 124 registers cannot fit a 253-byte PDU, so its frame carries
    // 123), byte count not twice the quantity: 03.
    EXPECT_EQ(f.handle(frame(9, 1, writeMultiplePdu(10, {}, 0, 0))).second, exceptionFrame(9, 0x10, 3));
    EXPECT_EQ(f.handle(frame(10, 1, writeMultiplePdu(10, std::vector<uint16_t>(123, 0), 124))).second,
              exceptionFrame(10, 0x10, 3));
    EXPECT_EQ(f.handle(frame(11, 1, writeMultiplePdu(10, {1, 2}, 3, 4))).second, exceptionFrame(11, 0x10, 3));
    EXPECT_EQ(f.writes.size(), 2u);
}

TEST(ModbusRequest, SplitHeadersWaitAndPipelinedRequestsAreEachAnswered) {
    Fixture f;
    const Bytes one = frame(1, 1, readPdu(3, 0, 2));
    for (size_t n = 0; n < one.size(); ++n) {
        Bytes out;
        const auto r = handleFrame(std::span(one.data(), n), f.table, 1, out);
        EXPECT_EQ(r.frame, Frame::Incomplete) << n;
        EXPECT_TRUE(out.empty());
    }
    Bytes two = one;
    const Bytes second = frame(2, 1, readPdu(4, 38, 2));
    two.insert(two.end(), second.begin(), second.end());
    Bytes out;
    const auto r1 = handleFrame(two, f.table, 1, out);
    ASSERT_EQ(r1.frame, Frame::Answered);
    const auto r2 = handleFrame(std::span(two).subspan(r1.consumed), f.table, 1, out);
    ASSERT_EQ(r2.frame, Frame::Answered);
    EXPECT_EQ(r1.consumed + r2.consumed, two.size());
    EXPECT_EQ(out, (Bytes{0, 1, 0, 0, 0, 7, 1, 3, 4, 0x03, 0xE8, 0x03, 0xE9,  //
                          0, 2, 0, 0, 0, 7, 1, 4, 4, 0x04, 0x0E, 0x04, 0x0F}));
}

TEST(ModbusRequest, BadHeadersAreMalformedAndWrongUnitsDropped) {
    Fixture f;
    // Protocol id 1: judged from 6 bytes on, whatever follows.
    Bytes bad = frame(1, 1, readPdu(3, 0, 1), -1, 1);
    EXPECT_EQ(f.handle(Bytes(bad.begin(), bad.begin() + 5)).first.frame, Frame::Incomplete);
    EXPECT_EQ(f.handle(Bytes(bad.begin(), bad.begin() + 6)).first.frame, Frame::Malformed);
    // Lengths 0, 1 (no function code), 255 and 65535 (PDU over 253 bytes).
    for (int len : {0, 1, 255, 65535}) {
        const Bytes b = frame(1, 1, readPdu(3, 0, 1), len);
        EXPECT_EQ(f.handle(Bytes(b.begin(), b.begin() + 6)).first.frame, Frame::Malformed) << len;
    }
    // Lengths in range but not what FC 03 needs (6): 2, 7, 254; judged once the function code is in.
    for (int len : {2, 5, 7, 254}) {
        const Bytes b = frame(1, 1, readPdu(3, 0, 1), len);
        EXPECT_EQ(f.handle(Bytes(b.begin(), b.begin() + 7)).first.frame, Frame::Incomplete) << len;
        const auto r = f.handle(b);
        EXPECT_EQ(r.first.frame, Frame::Malformed) << len;
        EXPECT_TRUE(r.second.empty());
    }
    // FC 16 whose length disagrees with its byte count.
    EXPECT_EQ(f.handle(frame(1, 1, writeMultiplePdu(10, {1, 2}, 2, 6))).first.frame, Frame::Malformed);
    EXPECT_EQ(f.handle(frame(1, 1, Bytes{0x10, 0, 10, 0})).first.frame, Frame::Malformed);
    // Another unit id: the whole frame is consumed, nothing answered.
    const Bytes other = frame(1, 2, readPdu(3, 0, 1));
    const auto r = f.handle(other);
    EXPECT_EQ(r.first.frame, Frame::Dropped);
    EXPECT_EQ(r.first.consumed, other.size());
    EXPECT_TRUE(r.second.empty());
    // A longest valid frame (FC 16 of 123 registers, length 254... 1 + 6 + 246 = 253) goes through.
    RegisterTable t(200);
    t.setWritable(0, 200, [](uint16_t, std::span<const uint16_t>) -> uint8_t { return 0; });
    Bytes out;
    EXPECT_EQ(
        handleFrame(frame(1, 1, writeMultiplePdu(0, std::vector<uint16_t>(123, 7))), t, 1, out).exception, 0);
}

ModbusServerOptions testOptions() {
    ModbusServerOptions o;
    o.port = 0;
    return o;
}

TEST(ModbusServer, StartErrorsSayWhatToDo) {
    RegisterTable t(10);
    ModbusServer a(t, testOptions());
    ASSERT_EQ(a.start(), "");
    ASSERT_GT(a.boundPort(), 0);
    ModbusServerOptions o = testOptions();
    o.port = a.boundPort();
    ModbusServer b(t, o);
    const std::string e = b.start();
    EXPECT_NE(e.find("is in use"), std::string::npos) << e;
    EXPECT_NE(e.find("--modbus-bind"), std::string::npos) << e;
    o.port = 0;
    o.bindAddress = "localhost";
    EXPECT_NE(ModbusServer(t, o).start().find("not a numeric"), std::string::npos);
    o.bindAddress = "192.0.2.1";  // TEST-NET-1: never an address of this machine (bind only, no traffic)
    EXPECT_NE(ModbusServer(t, o).start().find("not an address of this machine"), std::string::npos);
    if (::geteuid() != 0) {
        o.bindAddress = "127.0.0.1";
        o.port = 502;
        EXPECT_NE(ModbusServer(t, o).start().find("CAP_NET_BIND_SERVICE"), std::string::npos);
    }
}

TEST(ModbusServer, ServesOverTcpAndReportsClients) {
    Fixture f;
    ModbusServer s(f.table, testOptions());
    std::mutex m;
    std::vector<std::pair<std::string, bool>> changes;
    s.onClientChange([&](const std::string& peer, bool connected) {
        std::lock_guard<std::mutex> lock(m);
        changes.emplace_back(peer, connected);
    });
    ASSERT_EQ(s.start(), "");
    std::string localName;
    {
        testing::RawClient c(s.boundPort());
        ASSERT_TRUE(c.connected());
        sockaddr_in me{};
        socklen_t len = sizeof me;
        getsockname(c.fd(), reinterpret_cast<sockaddr*>(&me), &len);
        localName = "127.0.0.1:" + std::to_string(ntohs(me.sin_port));
        auto w = c.readRegisters(4, 0, 3);
        ASSERT_TRUE(w.has_value());
        EXPECT_EQ(*w, (std::vector<uint16_t>{1000, 1001, 1002}));
        // A header split over several segments, then two requests in one segment.
        const Bytes req = frame(7, 1, readPdu(3, 5, 1));
        for (size_t i = 0; i < req.size(); ++i) {
            ASSERT_TRUE(c.send(Bytes{req[i]}));
            std::this_thread::sleep_for(std::chrono::milliseconds(2));
        }
        auto r = c.recvFrame();
        ASSERT_TRUE(r.has_value());
        EXPECT_EQ(*r, (Bytes{0, 7, 0, 0, 0, 5, 1, 3, 2, 0x03, 0xED}));
        Bytes two = frame(8, 1, readPdu(3, 6, 1));
        const Bytes b = frame(9, 1, readPdu(3, 7, 1));
        two.insert(two.end(), b.begin(), b.end());
        ASSERT_TRUE(c.send(two));
        EXPECT_EQ(*c.recvFrame(), (Bytes{0, 8, 0, 0, 0, 5, 1, 3, 2, 0x03, 0xEE}));
        EXPECT_EQ(*c.recvFrame(), (Bytes{0, 9, 0, 0, 0, 5, 1, 3, 2, 0x03, 0xEF}));
        // Wrong unit: not answered, the connection stays (the next request is answered).
        ASSERT_TRUE(c.send(frame(10, 9, readPdu(3, 0, 1))));
        EXPECT_EQ(c.readRegisters(3, 1, 1, 1, 11), (std::vector<uint16_t>{1001}));
        EXPECT_TRUE(c.send(frame(12, 1, readPdu(3, 40, 1))));
        EXPECT_EQ(*c.recvFrame(), exceptionFrame(12, 3, 2));
        // Unit 0xFF, the guide's "not significant" value on TCP: answered, its unit id echoed.
        ASSERT_TRUE(c.send(frame(13, 0xFF, readPdu(3, 5, 1))));
        EXPECT_EQ(*c.recvFrame(), (Bytes{0, 13, 0, 0, 0, 5, 0xFF, 3, 2, 0x03, 0xED}));
    }
    ASSERT_TRUE(testing::waitUntil([&] { return s.stats().clientsNow == 0; }));
    const ModbusServerStats st = s.stats();
    EXPECT_EQ(st.accepted, 1);
    EXPECT_EQ(st.requests, 7);
    EXPECT_EQ(st.exceptions, 1);
    EXPECT_EQ(st.wrongUnit, 1);
    EXPECT_EQ(st.malformed, 0);
    std::lock_guard<std::mutex> lock(m);
    ASSERT_EQ(changes.size(), 2u);
    EXPECT_EQ(changes[0], std::make_pair(localName, true));
    EXPECT_EQ(changes[1], std::make_pair(localName, false));
}

// Refused requests leave a trace: counted per cause, the first of each logged with its client.
TEST(ModbusServer, RefusalsAreCountedPerCauseAndTheFirstOfEachLogged) {
    auto sink = std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(200);
    sink->set_pattern("%l %v");
    moduleLogger("modbus")->sinks().push_back(sink);
    Fixture f;
    ModbusServer s(f.table, testOptions());
    ASSERT_EQ(s.start(), "");
    std::string peer;
    {
        testing::RawClient c(s.boundPort());
        ASSERT_TRUE(c.connected());
        sockaddr_in me{};
        socklen_t len = sizeof me;
        getsockname(c.fd(), reinterpret_cast<sockaddr*>(&me), &len);
        peer = "127.0.0.1:" + std::to_string(ntohs(me.sin_port));
        uint16_t tid = 1;
        for (int i = 0; i < 3; ++i) {
            ASSERT_TRUE(c.send(frame(tid++, 2, readPdu(3, 0, 1))));  // unit 2: dropped
            ASSERT_TRUE(c.send(frame(tid, 1, readPdu(3, 38, 5))));   // past the table: 02
            EXPECT_EQ(*c.recvFrame(), exceptionFrame(tid++, 3, 2));
            ASSERT_TRUE(c.send(frame(tid, 1, Bytes{0x2B, 0x0E, 0x01, 0x00, 0x00})));  // FC 43: 01
            EXPECT_EQ(*c.recvFrame(), exceptionFrame(tid++, 0x2B, 1));
            ASSERT_TRUE(c.send(frame(tid, 1, readPdu(4, 0, 126))));  // more than 125: 03
            EXPECT_EQ(*c.recvFrame(), exceptionFrame(tid++, 4, 3));
            ASSERT_TRUE(c.send(frame(tid, 1, writeMultiplePdu(10, {0xDEAD}))));  // the handler's 03
            EXPECT_EQ(*c.recvFrame(), exceptionFrame(tid++, 16, 3));
        }
    }
    ASSERT_TRUE(testing::waitUntil([&] { return s.stats().clientsNow == 0; }));
    const ModbusServerStats st = s.stats();
    EXPECT_EQ(st.wrongUnit, 3);
    EXPECT_EQ(st.badAddress, 3);
    EXPECT_EQ(st.badFunction, 3);
    EXPECT_EQ(st.badQuantity, 3);
    EXPECT_EQ(st.refusedByHandler, 3);
    s.stop();
    auto count = [&](const std::string& needle) {
        int n = 0;
        for (const std::string& l : sink->last_formatted()) n += l.find(needle) != std::string::npos;
        return n;
    };
    EXPECT_EQ(count("requests for unit 2 ignored (configured 1"), 1);
    EXPECT_EQ(count("first from " + peer), 1);
    EXPECT_EQ(count(peer + " read registers 38..42: illegal data address"), 1);
    EXPECT_EQ(count(peer + " used function code 43"), 1);
    EXPECT_EQ(count(peer + " asked function 4 for 126 registers from 0: illegal quantity"), 1);
    auto& sinks = moduleLogger("modbus")->sinks();
    sinks.erase(std::remove(sinks.begin(), sinks.end(), sink), sinks.end());
}

// A write whose handler finishes later (a save on another thread): other clients are served
// meanwhile, the writer gets its answer when the handler says, and its next request after that.
TEST(ModbusServer, DeferredWritesAreAnsweredLaterWhileOthersAreServed) {
    RegisterTable table{20};
    std::mutex m;
    std::vector<RegisterTable::Done> pending;
    table.setWritableDeferrable(
        10, 4, [&](uint16_t start, std::span<const uint16_t> words, const RegisterTable::Done& done) {
            if (words[0] == 0xDEAD) return uint8_t{3};  // refused at once
            table.update(start, words);
            std::lock_guard<std::mutex> lock(m);
            pending.push_back(done);
            return RegisterTable::kDeferred;
        });
    ModbusServer s(table, testOptions());
    ASSERT_EQ(s.start(), "");
    testing::RawClient writer(s.boundPort()), poller(s.boundPort());
    // A write and a read pipelined in one segment: the read waits for the write's answer.
    Bytes two = frame(1, 1, writeMultiplePdu(10, {7, 8}));
    const Bytes read = frame(2, 1, readPdu(3, 10, 2));
    two.insert(two.end(), read.begin(), read.end());
    ASSERT_TRUE(writer.send(two));
    ASSERT_TRUE(testing::waitUntil([&] {
        std::lock_guard<std::mutex> lock(m);
        return pending.size() == 1;
    }));
    for (int i = 0; i < 5; ++i)
        EXPECT_EQ(poller.readRegisters(3, 0, 2, 1, static_cast<uint16_t>(100 + i)),
                  (std::vector<uint16_t>{0, 0}));
    EXPECT_FALSE(writer.recvFrame(200).has_value());  // not answered yet
    {
        std::lock_guard<std::mutex> lock(m);
        std::thread([done = pending[0]] { done(0); }).join();  // from another thread, as the saver does
    }
    EXPECT_EQ(*writer.recvFrame(), (Bytes{0, 1, 0, 0, 0, 6, 1, 0x10, 0, 10, 0, 2}));
    EXPECT_EQ(*writer.recvFrame(), (Bytes{0, 2, 0, 0, 0, 7, 1, 3, 4, 0, 7, 0, 8}));
    // A deferred refusal (04) is an exception like any other; an immediate one (03) as before.
    ASSERT_TRUE(writer.send(frame(3, 1, writeMultiplePdu(12, {1}))));
    ASSERT_TRUE(testing::waitUntil([&] {
        std::lock_guard<std::mutex> lock(m);
        return pending.size() == 2;
    }));
    {
        std::lock_guard<std::mutex> lock(m);
        pending[1](4);
    }
    EXPECT_EQ(*writer.recvFrame(), exceptionFrame(3, 0x10, 4));
    ASSERT_TRUE(writer.send(frame(4, 1, writeMultiplePdu(12, {0xDEAD}))));
    EXPECT_EQ(*writer.recvFrame(), exceptionFrame(4, 0x10, 3));
    s.stop();
    // A late answer after the server stopped goes nowhere (no crash, no write to a closed fd).
    std::lock_guard<std::mutex> lock(m);
    pending[0](0);
}

TEST(ModbusServer, MalformedFrameClosesOnlyItsConnection) {
    Fixture f;
    ModbusServer s(f.table, testOptions());
    ASSERT_EQ(s.start(), "");
    testing::RawClient good(s.boundPort());
    int n = 0;
    for (int len : {0, 1, 2, 7, 254, 65535}) {
        testing::RawClient bad(s.boundPort());
        // A good request first: it is answered before the bad frame closes the connection.
        Bytes b = frame(1, 1, readPdu(3, 0, 1));
        Bytes m = frame(2, 1, readPdu(3, 0, 1), len);
        if (len == 254) m.resize(7 + 253, 0);  // all the bytes its length announces
        b.insert(b.end(), m.begin(), m.end());
        ASSERT_TRUE(bad.send(b));
        EXPECT_EQ(*bad.recvFrame(), (Bytes{0, 1, 0, 0, 0, 5, 1, 3, 2, 0x03, 0xE8})) << len;
        EXPECT_TRUE(bad.closedByPeer()) << len;
        ++n;
        EXPECT_EQ(good.readRegisters(3, 0, 1, 1, static_cast<uint16_t>(n)), (std::vector<uint16_t>{1000}));
    }
    testing::RawClient pid(s.boundPort());
    ASSERT_TRUE(pid.send(frame(1, 1, readPdu(3, 0, 1), -1, 0x0102)));
    EXPECT_TRUE(pid.closedByPeer());
    EXPECT_EQ(s.stats().malformed, 7);
    EXPECT_TRUE(good.readRegisters(3, 0, 1).has_value());
}

// A block whose words all carry one counter: a read that mixed two updates would see two counters.
TEST(ModbusServer, BlockUpdatesAreAtomicForReaders) {
    constexpr uint16_t kBlock = 20;
    RegisterTable table(64);
    // Consistent from the start: all-zero words would read as a torn block before the first update.
    std::vector<uint16_t> first(kBlock);
    for (uint16_t i = 0; i < kBlock; ++i) first[i] = i;
    table.update(3, first);
    ModbusServer s(table, testOptions());
    ASSERT_EQ(s.start(), "");
    std::atomic<bool> done{false};
    std::atomic<int64_t> updates{0};
    std::thread updater([&] {
        // 1 kHz, as the measurements at their fastest; sleep_until keeps the rate without spinning.
        auto next = std::chrono::steady_clock::now();
        uint32_t counter = 0;
        std::vector<uint16_t> w(kBlock);
        while (!done) {
            ++counter;
            for (uint16_t i = 0; i < kBlock; ++i) w[i] = static_cast<uint16_t>((counter * 31u + i) & 0xFFFF);
            table.update(3, w);
            ++updates;
            next += std::chrono::microseconds(1000);
            std::this_thread::sleep_until(next);
        }
    });
    auto consistent = [](std::span<const uint16_t> w) {
        for (uint16_t i = 1; i < w.size(); ++i)
            if (static_cast<uint16_t>(w[i] - w[0]) != i) return false;
        return true;
    };
    // Over the network too, from two clients, while the direct reads run.
    std::atomic<int64_t> netBad{0}, netReads{0};
    std::vector<std::thread> net;
    for (int k = 0; k < 2; ++k) {
        net.emplace_back([&, k] {
            testing::RawClient c(s.boundPort());
            for (int i = 0; i < 3000 && !done; ++i) {
                auto w = c.readRegisters(k % 2 ? 4 : 3, 3, kBlock, 1, static_cast<uint16_t>(i));
                if (!w || !consistent(*w)) ++netBad;
                ++netReads;
            }
        });
    }
    int64_t bad = 0;
    std::vector<uint16_t> r(kBlock);
    for (int i = 0; i < 1'000'000; ++i) {
        ASSERT_TRUE(table.read(3, r));
        if (!consistent(r)) ++bad;
    }
    // Let the network readers see a good number of updates as well.
    testing::waitUntil([&] { return netReads >= 6000; }, 60000);
    done = true;
    updater.join();
    for (auto& t : net) t.join();
    EXPECT_EQ(bad, 0);
    EXPECT_EQ(netBad, 0);
    EXPECT_GT(updates.load(), 10);
    EXPECT_EQ(netReads.load(), 6000);
}

}  // namespace
}  // namespace hotgauge::io
