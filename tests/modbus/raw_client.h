// Test helpers for the Modbus tests: a raw-socket client (blocking with timeouts), frame builders, a
// subprocess runner, and a wait-until helper (conditions with generous timeouts, never timing assertions).
#pragma once

#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "tests/support/loopback.h"

namespace hotgauge::io::testing {

using Bytes = std::vector<uint8_t>;

inline void put16(Bytes& b, uint16_t v) {
    b.push_back(static_cast<uint8_t>(v >> 8));
    b.push_back(static_cast<uint8_t>(v & 0xFF));
}

// An MBAP frame around a PDU; length, protocol id can be forced for malformed frames.
inline Bytes frame(uint16_t tid, uint8_t unit, const Bytes& pdu, int lengthOverride = -1,
                   uint16_t protocol = 0) {
    Bytes b;
    put16(b, tid);
    put16(b, protocol);
    put16(b, static_cast<uint16_t>(lengthOverride >= 0 ? lengthOverride : 1 + static_cast<int>(pdu.size())));
    b.push_back(unit);
    b.insert(b.end(), pdu.begin(), pdu.end());
    return b;
}

inline Bytes readPdu(uint8_t fc, uint16_t start, uint16_t count) {
    Bytes p{fc};
    put16(p, start);
    put16(p, count);
    return p;
}

inline Bytes writeMultiplePdu(uint16_t start, const std::vector<uint16_t>& words, int quantityOverride = -1,
                              int byteCountOverride = -1) {
    Bytes p{0x10};
    put16(p, start);
    put16(p,
          static_cast<uint16_t>(quantityOverride >= 0 ? quantityOverride : static_cast<int>(words.size())));
    p.push_back(static_cast<uint8_t>(byteCountOverride >= 0 ? byteCountOverride
                                                            : 2 * static_cast<int>(words.size())));
    for (uint16_t w : words) put16(p, w);
    return p;
}

// Until `cond` holds or `timeoutMs` passes; polls every 5 ms.
inline bool waitUntil(const std::function<bool()>& cond, int timeoutMs = 20000) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeoutMs);
    while (std::chrono::steady_clock::now() < end) {
        if (cond()) return true;
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return cond();
}

class RawClient {
  public:
    RawClient() = default;
    explicit RawClient(int port) { connectTo(port); }
    ~RawClient() { close(); }
    RawClient(RawClient&& o) noexcept : fd_(o.fd_) { o.fd_ = -1; }
    RawClient& operator=(RawClient&& o) noexcept {
        if (this != &o) {
            close();
            fd_ = o.fd_;
            o.fd_ = -1;
        }
        return *this;
    }

    bool connectTo(int port) {
        close();
        fd_ = testsupport::connectLoopback(port);
        if (fd_ < 0) return false;
        const int one = 1;
        setsockopt(fd_, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
        return true;
    }
    bool connected() const { return fd_ >= 0; }
    int fd() const { return fd_; }
    void close() {
        if (fd_ >= 0) ::close(fd_);
        fd_ = -1;
    }

    bool send(const Bytes& b) {
        size_t off = 0;
        while (off < b.size()) {
            const ssize_t n = ::send(fd_, b.data() + off, b.size() - off, MSG_NOSIGNAL);
            if (n <= 0) return false;
            off += static_cast<size_t>(n);
        }
        return true;
    }

    // Exactly n bytes, or nullopt on timeout or EOF.
    std::optional<Bytes> recvExact(size_t n, int timeoutMs = 10000) {
        Bytes out;
        const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeoutMs);
        while (out.size() < n) {
            const auto left =
                std::chrono::duration_cast<std::chrono::milliseconds>(end - std::chrono::steady_clock::now())
                    .count();
            if (left <= 0) return std::nullopt;
            pollfd p{fd_, POLLIN, 0};
            if (::poll(&p, 1, static_cast<int>(left)) <= 0) return std::nullopt;
            uint8_t buf[512];
            const ssize_t r = ::recv(fd_, buf, std::min(sizeof buf, n - out.size()), 0);
            if (r <= 0) return std::nullopt;
            out.insert(out.end(), buf, buf + r);
        }
        return out;
    }

    // One whole response frame (header, then its length's worth).
    std::optional<Bytes> recvFrame(int timeoutMs = 10000) {
        auto h = recvExact(7, timeoutMs);
        if (!h) return std::nullopt;
        const size_t len = static_cast<size_t>(((*h)[4] << 8) | (*h)[5]);
        if (len < 1) return h;
        auto rest = recvExact(len - 1, timeoutMs);
        if (!rest) return std::nullopt;
        h->insert(h->end(), rest->begin(), rest->end());
        return h;
    }

    // True when the server closed the connection (EOF or reset) within the timeout.
    bool closedByPeer(int timeoutMs = 10000) {
        const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeoutMs);
        while (true) {
            const auto left =
                std::chrono::duration_cast<std::chrono::milliseconds>(end - std::chrono::steady_clock::now())
                    .count();
            if (left <= 0) return false;
            pollfd p{fd_, POLLIN, 0};
            if (::poll(&p, 1, static_cast<int>(left)) <= 0) return false;
            uint8_t buf[512];
            const ssize_t r = ::recv(fd_, buf, sizeof buf, 0);
            if (r <= 0) return true;  // anything before EOF (answers already sent) is skipped
        }
    }

    // A holding/input register read; the words, or nullopt when not answered normally.
    std::optional<std::vector<uint16_t>> readRegisters(uint8_t fc, uint16_t start, uint16_t count,
                                                       uint8_t unit = 1, uint16_t tid = 1) {
        if (!send(frame(tid, unit, readPdu(fc, start, count)))) return std::nullopt;
        auto r = recvFrame();
        if (!r || r->size() != 9u + 2u * count || (*r)[7] != fc) return std::nullopt;
        if ((((*r)[0] << 8) | (*r)[1]) != tid) return std::nullopt;
        std::vector<uint16_t> w(count);
        for (uint16_t i = 0; i < count; ++i)
            w[i] = static_cast<uint16_t>(((*r)[9 + 2 * i] << 8) | (*r)[10 + 2 * i]);
        return w;
    }

  private:
    int fd_ = -1;
};

struct RunResult {
    int exitCode = -1;
    std::string output;  // stdout and stderr
};

// Runs a shell command, capturing its output (stderr folded in).
inline RunResult run(const std::string& command) {
    RunResult r;
    FILE* p = ::popen((command + " 2>&1").c_str(), "r");
    if (!p) return r;
    char buf[4096];
    size_t n;
    while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.output.append(buf, n);
    const int status = ::pclose(p);
    r.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return r;
}

}  // namespace hotgauge::io::testing
