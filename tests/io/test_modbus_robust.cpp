// The server under hostile and careless clients: malformed floods, slow drips, idle and excess connections,
// clients that never read — while well-behaved pollers are answered, every time, correctly.
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <algorithm>
#include <atomic>
#include <thread>

#include "io/modbus_server.h"
#include "tests/modbus/raw_client.h"

namespace hotgauge::io {
namespace {

using testing::Bytes;
using testing::frame;
using testing::RawClient;
using testing::readPdu;

constexpr uint16_t kRegisters = 64;

std::vector<uint16_t> expectedBlock(uint16_t start, uint16_t n) {
    std::vector<uint16_t> w(n);
    for (uint16_t i = 0; i < n; ++i) w[i] = static_cast<uint16_t>(0x1000 + start + i);
    return w;
}

void fill(RegisterTable& t) { t.update(0, expectedBlock(0, kRegisters)); }

// A well-behaved PLC: reads 20 registers every 10 ms on one connection until told to stop; counts what
// was answered correctly and what was not, and keeps each round trip (the bench's figure, not asserted).
struct Poller {
    std::atomic<int64_t> ok{0}, bad{0};
    std::vector<double> latencyMs;
    std::thread thread;
    void start(int port, std::atomic<bool>& stop, uint16_t start) {
        thread = std::thread([this, port, &stop, start] {
            RawClient c(port);
            auto next = std::chrono::steady_clock::now();
            uint16_t tid = 0;
            while (!stop) {
                const auto t0 = std::chrono::steady_clock::now();
                auto w = c.readRegisters(3, start, 20, 1, ++tid);
                latencyMs.push_back(
                    std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
                if (w && *w == expectedBlock(start, 20))
                    ++ok;
                else
                    ++bad;
                next += std::chrono::milliseconds(10);
                std::this_thread::sleep_until(next);
            }
        });
    }
    void join() { thread.join(); }
};

double percentile(std::vector<double> v, double p) {
    if (v.empty()) return 0;
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, static_cast<size_t>(p * static_cast<double>(v.size())))];
}

// One hostile client: `frames` frames of eleven kinds in turn. Malformed ones must close the connection
// (it waits for that, then reconnects); the good ones mixed in must be answered exactly.
struct AttackCounts {
    int64_t malformed = 0, wrongUnit = 0, answered = 0, failures = 0;
};

AttackCounts attack(int port, int frames, int seed) {
    AttackCounts n;
    RawClient c(port);
    uint16_t tid = static_cast<uint16_t>(seed * 1000);
    auto expectAnswer = [&](uint16_t t, uint16_t start) {
        auto r = c.recvFrame();
        const Bytes want = [&] {
            Bytes b{static_cast<uint8_t>(t >> 8), static_cast<uint8_t>(t), 0, 0, 0, 5, 1, 3, 2};
            const uint16_t v = expectedBlock(start, 1)[0];
            b.push_back(static_cast<uint8_t>(v >> 8));
            b.push_back(static_cast<uint8_t>(v));
            return b;
        }();
        if (r && *r == want)
            ++n.answered;
        else
            ++n.failures;
    };
    auto expectClosed = [&] {
        ++n.malformed;
        if (!c.closedByPeer()) ++n.failures;
        c.connectTo(port);
    };
    for (int i = 0; i < frames; ++i) {
        const uint16_t start = static_cast<uint16_t>((i * 7 + seed) % kRegisters);
        switch ((i + seed) % 11) {
            case 0:
                c.send(frame(++tid, 1, readPdu(3, start, 1), -1, static_cast<uint16_t>(1 + i)));
                expectClosed();
                break;
            case 1:
                c.send(frame(++tid, 1, {}, 0));
                expectClosed();
                break;
            case 2:
                c.send(frame(++tid, 1, {}, 1));
                expectClosed();
                break;
            case 3:
                c.send(frame(++tid, 1, Bytes{3}, 2));
                expectClosed();
                break;
            case 4:
                c.send(frame(++tid, 1, Bytes{3, 0, 0, 0, 1, 0}, 7));
                expectClosed();
                break;
            case 5: {
                Bytes b = frame(++tid, 1, readPdu(3, 0, 1), 254);
                b.resize(7 + 253, 0xA5);
                c.send(b);
                expectClosed();
                break;
            }
            case 6:
                c.send(frame(++tid, 1, readPdu(3, 0, 1), 65535));
                expectClosed();
                break;
            case 7:
                c.send(frame(++tid, 1, testing::writeMultiplePdu(0, {1, 2}, 2, 9)));
                expectClosed();
                break;
            case 8: {  // a header split over three segments
                const Bytes b = frame(++tid, 1, readPdu(3, start, 1));
                c.send(Bytes(b.begin(), b.begin() + 3));
                std::this_thread::sleep_for(std::chrono::milliseconds(1));
                c.send(Bytes(b.begin() + 3, b.begin() + 8));
                std::this_thread::sleep_for(std::chrono::milliseconds(1));
                c.send(Bytes(b.begin() + 8, b.end()));
                expectAnswer(tid, start);
                break;
            }
            case 9: {  // two requests in one segment
                Bytes b = frame(++tid, 1, readPdu(3, start, 1));
                const uint16_t first = tid;
                const Bytes b2 = frame(++tid, 1, readPdu(3, static_cast<uint16_t>(start ^ 1), 1));
                b.insert(b.end(), b2.begin(), b2.end());
                c.send(b);
                expectAnswer(first, start);
                expectAnswer(tid, static_cast<uint16_t>(start ^ 1));
                break;
            }
            case 10: {  // another unit id: dropped; the next request's answer is the first that comes back
                c.send(frame(++tid, 7, readPdu(3, start, 1)));
                ++n.wrongUnit;
                c.send(frame(++tid, 1, readPdu(3, start, 1)));
                expectAnswer(tid, start);
                break;
            }
        }
    }
    return n;
}

TEST(ModbusRobust, MalformedFloodWhilePollersMissNothing) {
    RegisterTable table(kRegisters);
    fill(table);
    ModbusServerOptions o;
    o.port = 0;
    o.maxClients = 24;  // 8 pollers + 8 attackers, with room for a reconnect racing the server's close
    ModbusServer server(table, o);
    ASSERT_EQ(server.start(), "");
    std::atomic<bool> stop{false};
    std::vector<Poller> pollers(8);
    for (size_t i = 0; i < pollers.size(); ++i)
        pollers[i].start(server.boundPort(), stop, static_cast<uint16_t>(i * 5));

    std::vector<AttackCounts> counts(8);
    std::vector<std::thread> attackers;
    for (int k = 0; k < 8; ++k)
        attackers.emplace_back([&, k] { counts[k] = attack(server.boundPort(), 1250, k); });
    for (auto& t : attackers) t.join();
    stop = true;
    for (auto& p : pollers) p.join();

    AttackCounts total;
    for (const auto& c : counts) {
        total.malformed += c.malformed;
        total.wrongUnit += c.wrongUnit;
        total.answered += c.answered;
        total.failures += c.failures;
    }
    EXPECT_EQ(total.failures, 0);
    const ModbusServerStats s = server.stats();
    EXPECT_EQ(s.malformed, total.malformed);
    EXPECT_EQ(s.wrongUnit, total.wrongUnit);
    EXPECT_GT(total.malformed, 5000);
    std::vector<double> all;
    int64_t ok = 0;
    for (auto& p : pollers) {
        EXPECT_EQ(p.bad, 0);
        EXPECT_GT(p.ok, 0);
        ok += p.ok;
        all.insert(all.end(), p.latencyMs.begin(), p.latencyMs.end());
    }
    EXPECT_EQ(s.requests, ok + total.answered);
    // For the record (bench/bench_modbus.cpp measures it properly): no assertion on time.
    std::printf("pollers: %lld requests, p50 %.2f ms, p99 %.2f ms, max %.2f ms\n", static_cast<long long>(ok),
                percentile(all, 0.5), percentile(all, 0.99), percentile(all, 1.0));
}

TEST(ModbusRobust, SlowDripDoesNotHoldOtherClients) {
    RegisterTable table(kRegisters);
    fill(table);
    ModbusServerOptions o;
    o.port = 0;
    ModbusServer server(table, o);
    ASSERT_EQ(server.start(), "");
    std::atomic<bool> stop{false};
    std::vector<Poller> pollers(2);
    for (size_t i = 0; i < pollers.size(); ++i)
        pollers[i].start(server.boundPort(), stop, static_cast<uint16_t>(i));

    RawClient drip(server.boundPort());
    const Bytes req = frame(77, 1, readPdu(4, 10, 2));
    int64_t answeredDuringDrip = 0;
    for (size_t i = 0; i < req.size(); ++i) {
        ASSERT_TRUE(drip.send(Bytes{req[i]}));
        if (i + 1 < req.size()) {
            const int64_t before = pollers[0].ok + pollers[1].ok;
            std::this_thread::sleep_for(std::chrono::milliseconds(400));
            answeredDuringDrip += pollers[0].ok + pollers[1].ok - before;
        }
    }
    auto r = drip.recvFrame();
    ASSERT_TRUE(r.has_value());
    EXPECT_EQ(*r, (Bytes{0, 77, 0, 0, 0, 7, 1, 4, 4, 0x10, 0x0A, 0x10, 0x0B}));
    stop = true;
    for (auto& p : pollers) p.join();
    // The pollers were answered while the drip's request was half in: nobody waited for it.
    EXPECT_GT(answeredDuringDrip, 0);
    for (auto& p : pollers) EXPECT_EQ(p.bad, 0);
}

TEST(ModbusRobust, IdleAndExcessConnectionsGiveWayPollersStay) {
    RegisterTable table(kRegisters);
    fill(table);
    ModbusServerOptions o;
    o.port = 0;
    o.maxClients = 8;
    o.idleTimeoutMs = 1500;
    ModbusServer server(table, o);
    ASSERT_EQ(server.start(), "");
    std::atomic<bool> stop{false}, sampling{true};
    std::atomic<int64_t> maxClients{0};
    std::thread sampler([&] {
        while (sampling) {
            maxClients = std::max(maxClients.load(), server.stats().clientsNow);
            std::this_thread::sleep_for(std::chrono::milliseconds(1));
        }
    });
    std::vector<Poller> pollers(2);
    for (size_t i = 0; i < pollers.size(); ++i)
        pollers[i].start(server.boundPort(), stop, static_cast<uint16_t>(i));
    ASSERT_TRUE(testing::waitUntil([&] { return pollers[0].ok > 0 && pollers[1].ok > 0; }));

    // cap + 5 silent connections, one by one: at the cap the idlest gives way (never a poller: they read
    // every 10 ms); the rest are closed by the idle timeout.
    std::vector<RawClient> idle;
    for (int i = 0; i < o.maxClients + 5; ++i) {
        idle.emplace_back(server.boundPort());
        ASSERT_TRUE(idle.back().connected());
        ASSERT_TRUE(testing::waitUntil([&] { return server.stats().accepted == 2 + i + 1; }));
    }
    for (auto& c : idle) EXPECT_TRUE(c.closedByPeer(20000));
    stop = true;
    for (auto& p : pollers) p.join();
    sampling = false;
    sampler.join();
    const ModbusServerStats s = server.stats();
    EXPECT_LE(maxClients.load(), o.maxClients);
    EXPECT_EQ(s.evicted + s.closedIdle, o.maxClients + 5);
    EXPECT_GE(s.evicted, 1);
    EXPECT_GE(s.closedIdle, 1);
    for (auto& p : pollers) {
        EXPECT_EQ(p.bad, 0);
        EXPECT_GT(p.ok, 0);
    }
}

TEST(ModbusRobust, ClientThatNeverReadsIsClosed) {
    RegisterTable table(kRegisters);
    fill(table);
    ModbusServerOptions o;
    o.port = 0;
    ModbusServer server(table, o);
    ASSERT_EQ(server.start(), "");
    std::atomic<bool> stop{false};
    Poller poller;
    poller.start(server.boundPort(), stop, 3);

    // A small receive window so the kernel cannot absorb the responses for it.
    const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    const int small = 4096;
    setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &small, sizeof small);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<uint16_t>(server.boundPort()));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ASSERT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
    Bytes burst;
    for (int i = 0; i < 100; ++i) {
        const Bytes f = frame(static_cast<uint16_t>(i), 1, readPdu(3, 0, 60));
        burst.insert(burst.end(), f.begin(), f.end());
    }
    // 100 requests at a time (each answered with 127 bytes), until the server gives up on us.
    for (int round = 0; round < 2000 && server.stats().closedOverflow == 0; ++round) {
        if (::send(fd, burst.data(), burst.size(), MSG_NOSIGNAL) <= 0) break;
    }
    ASSERT_TRUE(testing::waitUntil([&] { return server.stats().closedOverflow == 1; }));
    ::close(fd);
    stop = true;
    poller.join();
    EXPECT_EQ(poller.bad, 0);
    EXPECT_GT(poller.ok, 0);
}

TEST(ModbusRobust, SilentConnectionClosedAfterIdleTimeout) {
    RegisterTable table(kRegisters);
    fill(table);
    ModbusServerOptions o;
    o.port = 0;
    o.idleTimeoutMs = 300;
    ModbusServer server(table, o);
    ASSERT_EQ(server.start(), "");
    RawClient silent(server.boundPort());
    RawClient busy(server.boundPort());
    // A client trickling a request it never completes is as idle as a silent one.
    RawClient trickle(server.boundPort());
    ASSERT_TRUE(trickle.send(Bytes{0, 1, 0}));
    for (int i = 0; i < 100; ++i) ASSERT_TRUE(busy.readRegisters(3, 0, 1).has_value());
    EXPECT_TRUE(silent.closedByPeer());
    EXPECT_TRUE(trickle.closedByPeer());
    ASSERT_TRUE(testing::waitUntil([&] { return server.stats().closedIdle >= 2; }));
    EXPECT_EQ(server.stats().malformed, 0);
}

// Descriptors above FD_SETSIZE (1024) are served like any other: poll() has no such limit (libmodbus'
// select() aborts the process there).
TEST(ModbusRobust, DescriptorsAboveFdSetSizeAreServed) {
    rlimit lim{};
    ASSERT_EQ(getrlimit(RLIMIT_NOFILE, &lim), 0);
    if (lim.rlim_max < 2048) GTEST_SKIP() << "hard descriptor limit " << lim.rlim_max << " below 2048";
    lim.rlim_cur = 2048;
    ASSERT_EQ(setrlimit(RLIMIT_NOFILE, &lim), 0);
    std::vector<int> filler;
    while (filler.empty() || filler.back() < FD_SETSIZE + 10) filler.push_back(::dup(0));
    RegisterTable table(kRegisters);
    fill(table);
    ModbusServerOptions o;
    o.port = 0;
    ModbusServer server(table, o);
    ASSERT_EQ(server.start(), "");
    RawClient c(server.boundPort());
    ASSERT_GT(c.fd(), FD_SETSIZE);
    EXPECT_EQ(c.readRegisters(4, 2, 3), expectedBlock(2, 3));
    server.stop();
    for (int fd : filler) ::close(fd);
}

// Out of descriptors: new connections wait (no spinning on the listening socket), the served ones go on,
// and once descriptors are free again the waiting connection is served.
TEST(ModbusRobust, OutOfDescriptorsWaitsAndRecovers) {
    RegisterTable table(kRegisters);
    fill(table);
    ModbusServerOptions o;
    o.port = 0;
    ModbusServer server(table, o);
    ASSERT_EQ(server.start(), "");
    RawClient served(server.boundPort());
    ASSERT_TRUE(served.readRegisters(3, 0, 1).has_value());
    rlimit lim{};
    ASSERT_EQ(getrlimit(RLIMIT_NOFILE, &lim), 0);
    const rlimit saved = lim;
    lim.rlim_cur = std::min<rlim_t>(lim.rlim_cur, 256);  // a soft limit of a million would take long to fill
    ASSERT_EQ(setrlimit(RLIMIT_NOFILE, &lim), 0);
    // Fill every descriptor left but one: the client's socket takes it, so the server's accept() fails.
    std::vector<int> filler;
    for (int fd = ::dup(0); fd >= 0; fd = ::dup(0)) filler.push_back(fd);
    ::close(filler.back());
    filler.pop_back();
    RawClient waiting(server.boundPort());  // the kernel completes the handshake; accept() gets EMFILE
    ASSERT_TRUE(waiting.connected());
    for (int i = 0; i < 20; ++i)
        ASSERT_TRUE(served.readRegisters(3, 1, 1, 1, static_cast<uint16_t>(i)).has_value());
    EXPECT_EQ(server.stats().accepted, 1);
    for (int fd : filler) ::close(fd);
    ASSERT_EQ(setrlimit(RLIMIT_NOFILE, &saved), 0);
    EXPECT_EQ(waiting.readRegisters(4, 5, 2), expectedBlock(5, 2));
    EXPECT_EQ(server.stats().accepted, 2);
}

}  // namespace
}  // namespace hotgauge::io
