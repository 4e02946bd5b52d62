// Poller latency of the Modbus server under a malformed-frame flood and a slow-drip client, against a naive
// blocking server (whole frame read from one client at a time, as a select-and-read loop does) in the same
// run; and with a PLC writing setpoints 100 times a second to the real register map (each write kept with
// fsync before its answer), against the same pollers without the writer.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <thread>
#include <vector>

#include "config/setpoints_file.h"
#include "io/atomic_file.h"
#include "io/log.h"
#include "io/modbus_request.h"
#include "io/modbus_server.h"
#include "io/modbus_words.h"
#include "pipeline/plc_interface.h"
#include "tests/modbus/raw_client.h"

namespace {

using namespace hotgauge::io;
using testing::Bytes;
using testing::frame;
using testing::RawClient;
using testing::readPdu;
using Clock = std::chrono::steady_clock;

constexpr int kPollers = 8, kAttackers = 8, kMalformedFrames = 10000;
constexpr auto kRun = std::chrono::seconds(6);  // > one slow-drip frame (12 bytes x 0.4 s)

// The naive server: poll() for readiness, then read the whole frame with blocking reads and answer it.
class NaiveServer {
  public:
    explicit NaiveServer(RegisterTable& t) : table_(t) {
        listen_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
        sockaddr_in a{};
        a.sin_family = AF_INET;
        a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
        ::bind(listen_, reinterpret_cast<sockaddr*>(&a), sizeof a);
        ::listen(listen_, 64);
        socklen_t len = sizeof a;
        getsockname(listen_, reinterpret_cast<sockaddr*>(&a), &len);
        port_ = ntohs(a.sin_port);
        thread_ = std::thread([this] { run(); });
    }
    ~NaiveServer() {
        stop_ = true;
        thread_.join();
        for (int fd : conns_) ::close(fd);
        ::close(listen_);
    }
    int port() const { return port_; }

  private:
    void run() {
        while (!stop_) {
            std::vector<pollfd> fds{{listen_, POLLIN, 0}};
            for (int fd : conns_) fds.push_back({fd, POLLIN, 0});
            if (::poll(fds.data(), fds.size(), 50) <= 0) continue;
            if (fds[0].revents & POLLIN) {
                const int fd = ::accept4(listen_, nullptr, nullptr, SOCK_CLOEXEC);
                const int one = 1;
                setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
                if (fd >= 0) conns_.push_back(fd);
            }
            for (size_t i = 1; i < fds.size(); ++i) {
                if (!(fds[i].revents & (POLLIN | POLLHUP | POLLERR))) continue;
                if (!serveOne(fds[i].fd)) {
                    ::close(fds[i].fd);
                    std::erase(conns_, fds[i].fd);
                }
            }
        }
    }
    bool serveOne(int fd) {
        uint8_t buf[modbus::kMaxAdu];
        if (::recv(fd, buf, 6, MSG_WAITALL) != 6) return false;  // the slow drip holds everyone here
        const size_t len = static_cast<size_t>((buf[4] << 8) | buf[5]);
        if (len < 2 || len > 1 + modbus::kMaxPdu) return false;
        if (::recv(fd, buf + 6, len, MSG_WAITALL) != static_cast<ssize_t>(len)) return false;
        std::vector<uint8_t> out;
        const auto r = modbus::handleFrame(std::span<const uint8_t>(buf, 6 + len), table_, 1, out);
        if (r.frame == modbus::Frame::Malformed) return false;
        return out.empty() ||
               ::send(fd, out.data(), out.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(out.size());
    }
    RegisterTable& table_;
    int listen_ = -1, port_ = 0;
    std::vector<int> conns_;
    std::atomic<bool> stop_{false};
    std::thread thread_;
};

struct Figures {
    int64_t requests = 0, missed = 0;
    double p50 = 0, p99 = 0, max = 0;
};

double percentile(std::vector<double>& v, int pct) {
    if (v.empty()) return 0;
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, v.size() * static_cast<size_t>(pct) / 100)];
}

// What the load runs besides the pollers.
enum class Load { Attack, SetpointWriter, PollersOnly };

// The PLC: nominal 150/151 mm alternately to registers 100-101 (FC 16) every 10 ms; the time
// from request to answer of each write (the answer comes once the value is on disk).
void writeSetpoints(int port, const std::atomic<bool>& stop, std::vector<double>& writeMs, int64_t& refused) {
    RawClient c(port);
    uint16_t tid = 0;
    auto next = Clock::now();
    for (int i = 0; !stop; ++i) {
        uint16_t w[2];
        encodeFloat32(i % 2 ? 151.0f : 150.0f, WordOrder::ABCD, w);
        const auto t0 = Clock::now();
        c.send(frame(++tid, 1, testing::writeMultiplePdu(100, {w[0], w[1]})));
        const auto r = c.recvFrame();
        writeMs.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
        if (!r || r->size() < 8 || ((*r)[7] & 0x80)) ++refused;
        next += std::chrono::milliseconds(10);
        if (next < Clock::now()) next = Clock::now();
        std::this_thread::sleep_until(next);
    }
}

Figures load(int port, Load what = Load::Attack, std::vector<double>* writeMs = nullptr,
             int64_t* refused = nullptr) {
    std::atomic<bool> stop{false};
    std::mutex m;
    std::vector<double> latencies;
    std::atomic<int64_t> missed{0};
    std::vector<std::thread> threads;
    for (int k = 0; k < kPollers; ++k) {
        threads.emplace_back([&, k] {
            RawClient c(port);
            std::vector<double> mine;
            auto next = Clock::now();
            uint16_t tid = 0;
            while (!stop) {
                const auto t0 = Clock::now();
                auto w = c.readRegisters(3, static_cast<uint16_t>(k), 20, 1, ++tid);
                mine.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
                if (!w) {
                    ++missed;
                    c.connectTo(port);
                }
                next += std::chrono::milliseconds(10);
                if (next < Clock::now()) next = Clock::now();
                std::this_thread::sleep_until(next);
            }
            std::lock_guard<std::mutex> lock(m);
            latencies.insert(latencies.end(), mine.begin(), mine.end());
        });
    }
    if (what == Load::SetpointWriter)
        threads.emplace_back([&] { writeSetpoints(port, stop, *writeMs, *refused); });
    std::atomic<int> sent{0};
    for (int k = 0; k < (what == Load::Attack ? kAttackers : 0); ++k) {
        threads.emplace_back([&, k] {
            const int lengths[] = {0, 1, 2, 7, 254, 65535};
            RawClient c(port);
            for (int i = 0; !stop && sent++ < kMalformedFrames; ++i) {
                Bytes b = (i % 7 == 6) ? frame(1, 1, readPdu(3, 0, 1), -1, 5)
                                       : frame(1, 1, readPdu(3, 0, 1), lengths[(i + k) % 6]);
                if (lengths[(i + k) % 6] == 254) b.resize(260, 0);
                c.send(b);
                c.closedByPeer(2000);
                c.connectTo(port);
            }
        });
    }
    if (what == Load::Attack)
        threads.emplace_back([&] {
            // One byte every 0.4 s, whole requests over and over.
            RawClient c(port);
            const Bytes req = frame(9, 1, readPdu(3, 0, 2));
            for (size_t i = 0; !stop; ++i) {
                c.send(Bytes{req[i % req.size()]});
                for (int t = 0; t < 40 && !stop; ++t)
                    std::this_thread::sleep_for(std::chrono::milliseconds(10));
            }
        });
    std::this_thread::sleep_for(kRun);
    stop = true;
    for (auto& t : threads) t.join();
    Figures f;
    std::sort(latencies.begin(), latencies.end());
    f.requests = static_cast<int64_t>(latencies.size());
    f.missed = missed;
    if (!latencies.empty()) {
        f.p50 = latencies[latencies.size() / 2];
        f.p99 = latencies[std::min(latencies.size() - 1, latencies.size() * 99 / 100)];
        f.max = latencies.back();
    }
    return f;
}

void print(const char* name, const Figures& f) {
    std::printf("  %-16s requests %6lld  missed %4lld  p50 %8.2f ms  p99 %8.2f ms  max %8.2f ms\n", name,
                static_cast<long long>(f.requests), static_cast<long long>(f.missed), f.p50, f.p99, f.max);
}

// The register map (PlcInterface) served as the daemon serves it, setpoints kept in a fresh folder.
int setpointWriterRun() {
    namespace fs = std::filesystem;
    const std::string dir = fs::temp_directory_path() / ("bench_modbus_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    std::printf(
        "\nbench_modbus: %d pollers as above, with and without one PLC writing setpoints every 10 ms "
        "(each kept with fsync in %s before its answer); %lld s each\n",
        kPollers, dir.c_str(), static_cast<long long>(kRun.count()));
    RegisterTable table(hotgauge::pipeline::reg::kTableSize);
    hotgauge::pipeline::PlcOptions po;
    const std::string path = dir + "/setpoints.yaml";
    po.persist = [path](const hotgauge::Setpoints& sp) {
        return writeFileAtomically(path, hotgauge::config::renderSetpointsYaml(sp));
    };
    hotgauge::pipeline::PlcInterface plc(table, po, hotgauge::Setpoints{});
    ModbusServerOptions o;
    o.port = 0;
    ModbusServer server(table, o);
    if (const std::string e = server.start(); !e.empty()) {
        std::fprintf(stderr, "%s\n", e.c_str());
        return 1;
    }
    const Figures quiet = load(server.boundPort(), Load::PollersOnly);
    std::vector<double> writeMs;
    int64_t refused = 0;
    const Figures written = load(server.boundPort(), Load::SetpointWriter, &writeMs, &refused);
    server.stop();

    // Baseline: the same save (temp, fsync, rename, fsync of the folder) done in the write handler on the
    // server thread, as hotgauged did before the saver thread.
    RegisterTable inline_(hotgauge::pipeline::reg::kTableSize);
    inline_.setWritable(100, 10, [&](uint16_t start, std::span<const uint16_t> w) -> uint8_t {
        hotgauge::Setpoints sp;
        sp.nominalMm = decodeFloat32(w.data(), WordOrder::ABCD);
        inline_.update(start, w);
        return writeFileAtomically(path, hotgauge::config::renderSetpointsYaml(sp)).empty() ? 0 : 4;
    });
    ModbusServer inlineServer(inline_, o);
    if (const std::string e = inlineServer.start(); !e.empty()) {
        std::fprintf(stderr, "%s\n", e.c_str());
        return 1;
    }
    std::vector<double> inlineWriteMs;
    int64_t inlineRefused = 0;
    const Figures inlineWritten =
        load(inlineServer.boundPort(), Load::SetpointWriter, &inlineWriteMs, &inlineRefused);
    inlineServer.stop();
    fs::remove_all(dir);
    print("without writer", quiet);
    print("with writer", written);
    print("saving inline", inlineWritten);
    std::printf(
        "  setpoint writes %zu (refused %lld): answer p50 %.2f ms, p99 %.2f ms; saving inline: p50 %.2f ms, "
        "p99 %.2f ms\n",
        writeMs.size(), static_cast<long long>(refused), percentile(writeMs, 50), percentile(writeMs, 99),
        percentile(inlineWriteMs, 50), percentile(inlineWriteMs, 99));
    const double ratio = quiet.p99 > 0 ? written.p99 / quiet.p99 : 0.0;
    std::printf(
        "  poller p99 with the writer %.2f ms, without %.2f ms (ratio %.2f), saving inline %.2f ms; "
        "target: with the writer <= 1.5 x without + 1 ms (scheduling noise on a shared machine): %s; inline "
        "/ "
        "ours: %.1fx\n",
        written.p99, quiet.p99, ratio, inlineWritten.p99,
        written.p99 <= 1.5 * quiet.p99 + 1.0 ? "met" : "NOT met",
        written.p99 > 0 ? inlineWritten.p99 / written.p99 : 0.0);
    return 0;
}

}  // namespace

int main() {
    (void)setLogLevel("error");  // thousands of closed connections are not news here
    RegisterTable table(64);
    std::vector<uint16_t> w(64);
    for (uint16_t i = 0; i < 64; ++i) w[i] = i;
    table.update(0, w);
    std::printf(
        "bench_modbus: %d pollers reading 20 registers every 10 ms; %d connections sending up to %d "
        "malformed "
        "frames; 1 client sending one byte every 0.4 s; %lld s per server\n",
        kPollers, kAttackers, kMalformedFrames, static_cast<long long>(kRun.count()));
    ModbusServerOptions o;
    o.port = 0;
    o.maxClients = 32;
    Figures ours, naive;
    {
        ModbusServer server(table, o);
        if (const std::string e = server.start(); !e.empty()) {
            std::fprintf(stderr, "%s\n", e.c_str());
            return 1;
        }
        ours = load(server.boundPort());
        const ModbusServerStats s = server.stats();
        std::printf("  (hotgauge server counted %lld malformed frames, %lld requests)\n",
                    static_cast<long long>(s.malformed), static_cast<long long>(s.requests));
    }
    {
        NaiveServer server(table);
        naive = load(server.port());
    }
    print("hotgauge server", ours);
    print("naive baseline", naive);
    std::printf("  poller p99 %.2f ms, target <= 20 ms: %s; baseline p99 / ours: %.0fx\n", ours.p99,
                ours.p99 <= 20.0 ? "met" : "NOT met", ours.p99 > 0 ? naive.p99 / ours.p99 : 0.0);
    return setpointWriterRun();
}
