// ModbusPusher: one connection to the PLC, an FC 16 write per period, reconnect with backoff.
#include "io/modbus_client.h"

#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <pthread.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <thread>
#include <vector>

#include "io/log.h"
#include "io/modbus_request.h"
#include "io/wakeup.h"

namespace hotgauge::io {
namespace {

using Clock = std::chrono::steady_clock;

int64_t msUntil(Clock::time_point t) {
    return std::max<int64_t>(0,
                             std::chrono::duration_cast<std::chrono::milliseconds>(t - Clock::now()).count());
}

}  // namespace

struct ModbusPusher::Impl {
    const RegisterTable& table;
    ModbusPushOptions options;
    std::string plc;  // "host:port" for the log
    std::shared_ptr<spdlog::logger> log = moduleLogger("modbus");

    std::thread thread;
    std::atomic<bool> stopping{false}, isReachable{false};
    std::atomic<int64_t> nWrites{0}, nFailures{0};
    Wakeup wakeup;  // stop() wakes the thread out of its polls
    int fd = -1;
    uint16_t transaction = 0;
    bool downLogged = false, everReached = false;
    int64_t failuresSinceDown = 0;
    uint8_t refusedLogged = 0;  // the exception code last logged, so a refusing PLC is logged once

    Impl(const RegisterTable& t, const ModbusPushOptions& o)
        : table(t), options(o), plc(o.host + ":" + std::to_string(o.port)) {}

    // Waits for `events` on the socket, or for stop(); false on timeout or stop.
    bool waitFor(short events, Clock::time_point deadline) {
        while (!stopping) {
            pollfd p[2] = {{fd, events, 0}, {wakeup.fd(), POLLIN, 0}};
            const int n = ::poll(p, 2, static_cast<int>(msUntil(deadline)));
            if (n < 0 && errno == EINTR) continue;
            if (n <= 0 || (p[1].revents & POLLIN)) return false;
            return true;
        }
        return false;
    }

    void sleepMs(int64_t ms) {
        pollfd p = {wakeup.fd(), POLLIN, 0};
        if (!stopping) (void)::poll(&p, 1, static_cast<int>(ms));
    }

    void closeSocket() {
        if (fd >= 0) ::close(fd);
        fd = -1;
    }

    std::string connectPlc() {
        addrinfo hints{};
        hints.ai_socktype = SOCK_STREAM;
        hints.ai_flags = AI_NUMERICSERV;
        addrinfo* res = nullptr;
        const int gai = getaddrinfo(options.host.c_str(), std::to_string(options.port).c_str(), &hints, &res);
        if (gai != 0 || !res) return "cannot resolve " + options.host + ": " + gai_strerror(gai);
        fd = ::socket(res->ai_family, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
        if (fd < 0) {
            freeaddrinfo(res);
            return std::string("socket: ") + std::strerror(errno);
        }
        const int rc = ::connect(fd, res->ai_addr, res->ai_addrlen);
        const int err = errno;
        freeaddrinfo(res);
        if (rc != 0 && err != EINPROGRESS) {
            closeSocket();
            return std::strerror(err);
        }
        if (rc != 0) {
            if (!waitFor(POLLOUT, Clock::now() + std::chrono::milliseconds(options.timeoutMs))) {
                closeSocket();
                return "connect timed out";
            }
            int soErr = 0;
            socklen_t len = sizeof soErr;
            getsockopt(fd, SOL_SOCKET, SO_ERROR, &soErr, &len);
            if (soErr != 0) {
                closeSocket();
                return std::strerror(soErr);
            }
        }
        const int one = 1;
        setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
        return "";
    }

    std::string sendAll(const std::vector<uint8_t>& frame, Clock::time_point deadline) {
        size_t sent = 0;
        while (sent < frame.size()) {
            const ssize_t n = ::send(fd, frame.data() + sent, frame.size() - sent, MSG_NOSIGNAL);
            if (n > 0) {
                sent += static_cast<size_t>(n);
            } else if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
                if (!waitFor(POLLOUT, deadline)) return "send timed out";
            } else if (n < 0 && errno == EINTR) {
                continue;
            } else {
                return std::string("send: ") + std::strerror(errno);
            }
        }
        return "";
    }

    std::string receive(std::vector<uint8_t>& buf, size_t want, Clock::time_point deadline) {
        while (buf.size() < want) {
            uint8_t chunk[modbus::kMaxAdu];
            const ssize_t n = ::recv(fd, chunk, std::min(sizeof chunk, want - buf.size()), 0);
            if (n > 0) {
                buf.insert(buf.end(), chunk, chunk + n);
            } else if (n == 0) {
                return "connection closed by the PLC";
            } else if (errno == EAGAIN || errno == EWOULDBLOCK) {
                if (!waitFor(POLLIN, deadline))
                    return "no response within " + std::to_string(options.timeoutMs) + " ms";
            } else if (errno != EINTR) {
                return std::string("receive: ") + std::strerror(errno);
            }
        }
        return "";
    }

    // One FC 16 write; "" when acknowledged, else why. *exception is set when the PLC answered with one.
    std::string writeBlock(uint16_t target, const uint16_t* words, uint16_t n, uint8_t* exception) {
        const uint16_t tid = ++transaction;
        std::vector<uint8_t> f;
        f.reserve(modbus::kMaxAdu);
        auto put16 = [&f](uint16_t v) {
            f.push_back(static_cast<uint8_t>(v >> 8));
            f.push_back(static_cast<uint8_t>(v & 0xFF));
        };
        put16(tid);
        put16(0);
        put16(static_cast<uint16_t>(1 + 6 + 2 * n));
        f.push_back(static_cast<uint8_t>(options.unitId));
        f.push_back(0x10);
        put16(target);
        put16(n);
        f.push_back(static_cast<uint8_t>(2 * n));
        for (uint16_t i = 0; i < n; ++i) put16(words[i]);

        const Clock::time_point deadline = Clock::now() + std::chrono::milliseconds(options.timeoutMs);
        if (std::string e = sendAll(f, deadline); !e.empty()) return e;
        std::vector<uint8_t> r;
        if (std::string e = receive(r, modbus::kMbapSize, deadline); !e.empty()) return e;
        const uint16_t rTid = static_cast<uint16_t>((r[0] << 8) | r[1]);
        const uint16_t rPid = static_cast<uint16_t>((r[2] << 8) | r[3]);
        const uint16_t rLen = static_cast<uint16_t>((r[4] << 8) | r[5]);
        if (rPid != 0 || rLen < 2 || rLen > 1 + modbus::kMaxPdu) return "malformed response header";
        if (std::string e = receive(r, modbus::kMbapSize + rLen - 1u, deadline); !e.empty()) return e;
        // One request at a time on this connection, and a timed-out one closes it: any other id is an error.
        if (rTid != tid) return "response to another transaction";
        const uint8_t fc = r[7];
        if (fc == 0x90 && rLen == 3) {
            *exception = r[8];
            return "PLC answered exception " + std::to_string(r[8]);
        }
        if (fc != 0x10 || rLen != 6) return "unexpected response (function " + std::to_string(fc) + ")";
        const uint16_t echoStart = static_cast<uint16_t>((r[8] << 8) | r[9]);
        const uint16_t echoCount = static_cast<uint16_t>((r[10] << 8) | r[11]);
        if (echoStart != target || echoCount != n) return "response echoes another range";
        return "";
    }

    // The log line first, then the state others read (reachable(), failures()): whoever sees the
    // change also finds its line in the log.
    void markFailed(const std::string& why) {
        ++failuresSinceDown;
        if (!downLogged) {
            log->warn("PLC {} unreachable ({}): retrying, backoff {}..{} ms", plc, why,
                      options.reconnectMinMs, options.reconnectMaxMs);
            downLogged = true;
        } else {
            log->debug("PLC {} still unreachable: {}", plc, why);
        }
        isReachable = false;
        ++nFailures;
    }

    void markReached() {
        if (isReachable) return;
        if (downLogged)
            log->info("PLC {} reachable again after {} failed attempts", plc, failuresSinceDown);
        else if (!everReached)
            log->info("writing {} registers to PLC {} from register {} every {} ms", options.count, plc,
                      options.targetStart, options.periodMs);
        downLogged = false;
        everReached = true;
        failuresSinceDown = 0;
        isReachable = true;
    }

    void run() {
        int64_t backoffMs = options.reconnectMinMs;
        std::vector<uint16_t> block(options.count);
        Clock::time_point next = Clock::now();
        while (!stopping) {
            if (fd < 0) {
                if (std::string e = connectPlc(); !e.empty()) {
                    if (stopping) break;
                    markFailed(e);
                    sleepMs(backoffMs);
                    backoffMs = std::min<int64_t>(backoffMs * 2, options.reconnectMaxMs);
                    continue;
                }
                next = Clock::now();
            }
            // One snapshot per period: all chunks of a block come from the same update.
            if (!table.read(options.sourceStart, block)) {
                log->error("push block {}+{} is past the table ({} registers): nothing pushed",
                           options.sourceStart, options.count, table.count());
                sleepMs(options.reconnectMaxMs);
                continue;
            }
            std::string error;
            uint8_t exception = 0;
            for (uint16_t done = 0; done < options.count && error.empty();) {
                const uint16_t n = std::min<uint16_t>(modbus::kMaxWriteQuantity, options.count - done);
                error = writeBlock(static_cast<uint16_t>(options.targetStart + done), block.data() + done, n,
                                   &exception);
                done = static_cast<uint16_t>(done + n);
            }
            if (stopping) break;
            if (error.empty()) {
                ++nWrites;
                refusedLogged = 0;
                markReached();
            } else if (exception != 0) {
                // The PLC is there but refuses (a wrong address or a protected range): say so once per code.
                ++nFailures;
                markReached();
                if (refusedLogged != exception)
                    log->warn("PLC {} refuses the write to registers {}+{}: exception {}", plc,
                              options.targetStart, options.count, exception);
                refusedLogged = exception;
            } else {
                closeSocket();
                markFailed(error);
                sleepMs(backoffMs);
                backoffMs = std::min<int64_t>(backoffMs * 2, options.reconnectMaxMs);
                continue;
            }
            backoffMs = options.reconnectMinMs;
            // A fixed cadence; after a stall the next write goes at once rather than in a burst.
            next += std::chrono::milliseconds(options.periodMs);
            if (next < Clock::now()) next = Clock::now();
            sleepMs(msUntil(next));
        }
        closeSocket();
    }
};

ModbusPusher::ModbusPusher(const RegisterTable& table, const ModbusPushOptions& options)
    : impl_(std::make_unique<Impl>(table, options)) {}

ModbusPusher::~ModbusPusher() { stop(); }

void ModbusPusher::start() {
    Impl& m = *impl_;
    if (m.thread.joinable()) return;
    if (std::string err = m.wakeup.open(); !err.empty())
        m.log->warn("PLC push: {} (stop may wait a period)", err);
    m.stopping = false;
    m.thread = std::thread([&m] {
        pthread_setname_np(pthread_self(), "hg-plc-push");  // top -H, ps -L
        m.run();
    });
}

void ModbusPusher::stop() {
    Impl& m = *impl_;
    if (!m.thread.joinable()) return;
    stopPollingThread(m.thread, m.stopping, m.wakeup);
    m.wakeup.close();
    m.isReachable = false;
}

bool ModbusPusher::reachable() const { return impl_->isReachable; }
int64_t ModbusPusher::writes() const { return impl_->nWrites; }
int64_t ModbusPusher::failures() const { return impl_->nFailures; }

}  // namespace hotgauge::io
