// ModbusServer: one poll() loop over the listening socket and every connection, each with its own buffers.
#include "io/modbus_server.h"

#include <arpa/inet.h>
#include <fcntl.h>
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
#include <mutex>
#include <thread>
#include <vector>

#include "io/log.h"
#include "io/modbus_request.h"
#include "io/wakeup.h"

namespace hotgauge::io {
namespace {

int64_t nowMs() {
    return std::chrono::duration_cast<std::chrono::milliseconds>(
               std::chrono::steady_clock::now().time_since_epoch())
        .count();
}

std::string peerName(const sockaddr_storage& a) {
    char host[INET6_ADDRSTRLEN] = "?";
    if (a.ss_family == AF_INET) {
        const auto* v4 = reinterpret_cast<const sockaddr_in*>(&a);
        inet_ntop(AF_INET, &v4->sin_addr, host, sizeof host);
        return std::string(host) + ":" + std::to_string(ntohs(v4->sin_port));
    }
    const auto* v6 = reinterpret_cast<const sockaddr_in6*>(&a);
    inet_ntop(AF_INET6, &v6->sin6_addr, host, sizeof host);
    // Appended piece by piece: GCC 12 warns falsely (-Wrestrict) about "[" + std::string.
    std::string name = "[";
    name += host;
    name += "]:";
    name += std::to_string(ntohs(v6->sin6_port));
    return name;
}

// What one read() takes from a connection per loop turn: a client flooding requests gets this much handled
// before every other connection has had its turn.
constexpr size_t kReadChunk = 4096;
// How long a malformed-frame warning holds back the next one (the rest go to debug, all are counted).
constexpr int64_t kWarnEveryMs = 10000;
// A repeated per-connection line (connected, closed, evicted, not reading): at most this many a second.
constexpr int kLinesPerSecond = 3;

}  // namespace

struct ModbusServer::Impl {
    // Nested, not in the anonymous namespace: GCC warns (-Wsubobject-linkage) in a unity build otherwise.
    struct Connection {
        int fd = -1;
        std::string peer;
        std::vector<uint8_t> in, out;
        size_t outSent = 0;  // bytes of `out` already sent
        int64_t lastRequestMs =
            0;                 // connect time, then the last complete request: "idle" is measured from here
        int64_t requests = 0;  // requests answered on this connection (for another unit id: not counted)
        uint64_t id = 0;       // this server's number for it: a deferred reply finds it by this
        bool waiting = false;  // a deferred write is not answered yet: its later requests wait (in order)
        modbus::LaterReply later;  // where a deferred write's response is posted (the mailbox)
    };
    // Responses of deferred writes, posted from the thread that finished them; the server thread
    // takes them when woken. Shared with those threads, so a late one after stop() finds it closed.
    struct Mailbox {
        std::mutex m;
        std::vector<std::pair<uint64_t, std::vector<uint8_t>>> replies;
        int wakeFd = -1;
        bool open = false;
    };

    RegisterTable& table;
    ModbusServerOptions options;
    std::function<void(const std::string&, bool)> onChange;
    std::shared_ptr<spdlog::logger> log = moduleLogger("modbus");

    int listenFd = -1;
    Wakeup wakeup;  // stop() and replies handed over from other threads wake the poll
    std::atomic<int> port{0};
    std::atomic<bool> stopping{false};
    std::thread thread;
    std::vector<Connection> conns;
    std::shared_ptr<Mailbox> mailbox = std::make_shared<Mailbox>();
    uint64_t nextConnectionId = 1;

    std::atomic<int64_t> clientsNow{0}, accepted{0}, closedIdle{0}, evicted{0}, requests{0}, exceptions{0},
        malformed{0}, wrongUnit{0}, closedOverflow{0}, closedByPeer{0}, badAddress{0}, badFunction{0},
        badQuantity{0}, refusedByHandler{0};
    bool refusalLogged[6] = {};  // per modbus::Refusal: its first occurrence is logged, all are counted
    int64_t acceptPausedUntilMs = 0;
    bool acceptPausedLogged = false;
    int64_t lastWarnMs = -kWarnEveryMs;
    int64_t warnsHeld = 0;
    // One limiter per repeated cause; the connection summary's window (0: nothing to report).
    LogLimiter connectLines{kLinesPerSecond, 1000}, closeLines{kLinesPerSecond, 1000},
        evictLines{kLinesPerSecond, 1000}, overflowLines{kLinesPerSecond, 1000};
    int64_t summaryStartMs = 0, summaryAccepted = 0, summaryEvicted = 0;
    std::string summaryLatestPeer;

    Impl(RegisterTable& t, const ModbusServerOptions& o) : table(t), options(o) {}

    void closeConnection(Connection& c, const char* why) {
        if (c.fd < 0) return;
        ::close(c.fd);
        c.fd = -1;
        --clientsNow;
        if (int64_t held = 0; log->should_log(spdlog::level::debug) && closeLines.allow(nowMs(), held))
            log->debug("{} closed: {}{}", c.peer, why, LogLimiter::heldBackText(held));
        if (onChange) onChange(c.peer, false);
    }

    void warnMalformed(const Connection& c, const char* reason) {
        const int64_t now = nowMs();
        if (now - lastWarnMs >= kWarnEveryMs) {
            log->warn("{} sent a malformed frame ({}): connection closed{}", c.peer, reason,
                      warnsHeld ? fmt::format(" ({} more since the last warning)", warnsHeld) : "");
            lastWarnMs = now;
            warnsHeld = 0;
        } else {
            ++warnsHeld;
            log->debug("{} sent a malformed frame ({}): connection closed", c.peer, reason);
        }
    }

    // Counts a refused request by cause and logs the first of each cause with its client, so a
    // PLC programmer sees e.g. "requests for unit 2 ignored (configured 1)" once, not a flood.
    void noteRefusal(const Connection& c, const modbus::FrameOutcome& r) {
        using modbus::Refusal;
        std::atomic<int64_t>* counter = nullptr;
        switch (r.refusal) {
            case Refusal::None:
                return;
            case Refusal::WrongUnit:
                counter = &wrongUnit;
                break;
            case Refusal::BadAddress:
                counter = &badAddress;
                break;
            case Refusal::BadFunction:
                counter = &badFunction;
                break;
            case Refusal::BadQuantity:
                counter = &badQuantity;
                break;
            case Refusal::ByHandler:
                counter = &refusedByHandler;
                break;
        }
        ++*counter;
        bool& logged = refusalLogged[static_cast<int>(r.refusal)];
        if (logged) return;
        logged = true;
        const char* later = "; further ones are counted, not logged";
        switch (r.refusal) {
            case Refusal::WrongUnit:
                log->warn(
                    "requests for unit {} ignored (configured {}; 255 is answered too): first from {}{}",
                    r.unitId, options.unitId, c.peer, later);
                break;
            case Refusal::BadAddress:
                log->warn("{} {} registers {}..{}: illegal data address (exception 02; the map is 0..{}){}",
                          c.peer, r.function == 0x03 || r.function == 0x04 ? "read" : "wrote", r.start,
                          r.start + std::max<int>(r.quantity, 1) - 1, table.count() - 1, later);
                break;
            case Refusal::BadFunction:
                log->warn("{} used function code {}: not served (exception 01; 03, 04, 06 and 16 are){}",
                          c.peer, r.function, later);
                break;
            case Refusal::BadQuantity:
                log->warn("{} asked function {} for {} registers from {}: illegal quantity (exception 03){}",
                          c.peer, r.function, r.quantity, r.start, later);
                break;
            default:  // the handler logs why it refused a value
                break;
        }
    }

    // Sends what is pending without blocking; false when the connection had to be closed.
    bool flush(Connection& c) {
        while (c.outSent < c.out.size()) {
            const ssize_t n = ::send(c.fd, c.out.data() + c.outSent, c.out.size() - c.outSent, MSG_NOSIGNAL);
            if (n > 0) {
                c.outSent += static_cast<size_t>(n);
                continue;
            }
            if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) break;
            if (n < 0 && errno == EINTR) continue;
            ++closedByPeer;
            closeConnection(c, "send failed");
            return false;
        }
        if (c.outSent == c.out.size()) {
            c.out.clear();
            c.outSent = 0;
        } else if (c.out.size() - c.outSent > static_cast<size_t>(options.maxPendingOutputBytes)) {
            ++closedOverflow;
            if (int64_t held = 0; overflowLines.allow(nowMs(), held))
                log->info("{} does not read its responses ({} bytes waiting): connection closed{}", c.peer,
                          c.out.size() - c.outSent, LogLimiter::heldBackText(held));
            closeConnection(c, "output overflow");
            return false;
        } else if (c.outSent > 64 * 1024) {
            c.out.erase(c.out.begin(), c.out.begin() + static_cast<std::ptrdiff_t>(c.outSent));
            c.outSent = 0;
        }
        return true;
    }

    void readFrom(Connection& c) {
        uint8_t buf[kReadChunk];
        ssize_t n;
        do n = ::recv(c.fd, buf, sizeof buf, 0);
        while (n < 0 && errno == EINTR);
        if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return;
        if (n <= 0) {
            ++closedByPeer;
            closeConnection(c, n == 0 ? "closed by the client" : "receive failed");
            return;
        }
        c.in.insert(c.in.end(), buf, buf + n);
        serveFrames(c);
    }

    // Handles the complete requests in `c.in`, in order, up to a write whose answer comes later.
    void serveFrames(Connection& c) {
        size_t used = 0;
        while (!c.waiting) {
            const std::span<const uint8_t> rest(c.in.data() + used, c.in.size() - used);
            const modbus::FrameOutcome r =
                modbus::handleFrame(rest, table, static_cast<uint8_t>(options.unitId), c.out, c.later);
            if (r.frame == modbus::Frame::Incomplete) break;
            if (r.frame == modbus::Frame::Malformed) {
                ++malformed;
                warnMalformed(c, r.reason);
                // The requests before the bad frame were good: their answers go out if the socket takes them.
                if (c.out.size() > c.outSent)
                    (void)!::send(c.fd, c.out.data() + c.outSent, c.out.size() - c.outSent,
                                  MSG_NOSIGNAL | MSG_DONTWAIT);
                closeConnection(c, r.reason);
                return;
            }
            used += r.consumed;
            noteRefusal(c, r);
            if (r.frame == modbus::Frame::Dropped) continue;
            if (r.frame == modbus::Frame::Deferred) c.waiting = true;
            ++requests;
            if (r.exception != 0) ++exceptions;
            ++c.requests;
            c.lastRequestMs = nowMs();
        }
        c.in.erase(c.in.begin(), c.in.begin() + static_cast<std::ptrdiff_t>(used));
        flush(c);
    }

    // Deferred writes' responses, to their connections (gone ones are skipped); then what those
    // connections sent while they waited.
    void deliverLater() {
        std::vector<std::pair<uint64_t, std::vector<uint8_t>>> replies;
        {
            std::lock_guard<std::mutex> lock(mailbox->m);
            replies.swap(mailbox->replies);
        }
        for (auto& [id, bytes] : replies) {
            auto it = std::find_if(conns.begin(), conns.end(),
                                   [id = id](const Connection& c) { return c.id == id; });
            if (it == conns.end() || it->fd < 0) continue;
            if (bytes.size() > modbus::kMbapSize && (bytes[modbus::kMbapSize] & 0x80)) {
                ++exceptions;
                ++refusedByHandler;
            }
            it->out.insert(it->out.end(), bytes.begin(), bytes.end());
            it->waiting = false;
            it->lastRequestMs = nowMs();
            serveFrames(*it);
        }
    }

    modbus::LaterReply laterFor(uint64_t id) const {
        return [mb = mailbox, id](std::vector<uint8_t> response) {
            std::lock_guard<std::mutex> lock(mb->m);
            if (!mb->open) return;
            mb->replies.emplace_back(id, std::move(response));
            Wakeup::signal(mb->wakeFd);
        };
    }

    void acceptAll() {
        // Bounded per turn so a connect storm cannot starve the connections already served.
        for (int i = 0; i < 64; ++i) {
            sockaddr_storage addr{};
            socklen_t len = sizeof addr;
            const int fd =
                ::accept4(listenFd, reinterpret_cast<sockaddr*>(&addr), &len, SOCK_NONBLOCK | SOCK_CLOEXEC);
            if (fd < 0) {
                if (errno == EINTR || errno == ECONNABORTED) continue;
                if (errno != EAGAIN && errno != EWOULDBLOCK) {
                    // Out of descriptors (EMFILE) or similar: the pending connection stays readable, so
                    // polling it again at once would spin. Pause accepting for a moment, say so once.
                    if (!acceptPausedLogged)
                        log->warn("accept failed: {}: new connections wait", std::strerror(errno));
                    acceptPausedLogged = true;
                    acceptPausedUntilMs = nowMs() + 100;
                } else {
                    acceptPausedLogged = false;
                }
                return;
            }
            // Responses are small and the PLC waits for each one: do not let Nagle hold them back.
            const int one = 1;
            setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
            if (clientsNow >= options.maxClients) evictIdlest();
            Connection c;
            c.fd = fd;
            c.peer = peerName(addr);
            c.lastRequestMs = nowMs();
            c.id = nextConnectionId++;
            c.later = laterFor(c.id);
            conns.push_back(std::move(c));
            ++clientsNow;
            ++accepted;
            noteForSummary(conns.back().peer, false);
            if (int64_t held = 0; log->should_log(spdlog::level::debug) && connectLines.allow(nowMs(), held))
                log->debug("{} connected ({} clients){}", conns.back().peer, clientsNow.load(),
                           LogLimiter::heldBackText(held));
            if (onChange) onChange(conns.back().peer, true);
        }
    }

    // The Modbus TCP implementation guide (§4.2.1, connection management) advises closing the oldest unused
    // connection when a new one arrives at the limit: a PLC that reconnects after a power cut is never locked
    // out by its own dead connections. Who gives way, in this order (the oldest first within each):
    //   0. never completed a request, connected longer ago than the grace (a dead or silent client);
    //   1. completed requests, but none for longer than the grace (idle);
    //   2. just connected, its first request not yet in (within the grace);
    //   3. requests within the grace (an active poller).
    // By time alone a poller between two reads 10 ms apart looked idler than a connection opened a moment ago
    // that never asks anything; and without the grace, clients that had just connected were evicted in a
    // storm before old idle ones (4 of 55 slow starters).
    void evictIdlest() {
        const int64_t now = nowMs();
        auto rank = [&](const Connection& c) {
            const bool recent = now - c.lastRequestMs < options.firstRequestGraceMs;
            return c.requests == 0 ? (recent ? 2 : 0) : (recent ? 3 : 1);
        };
        auto idler = [&](const Connection& a, const Connection& b) {
            if (rank(a) != rank(b)) return rank(a) < rank(b);
            return a.lastRequestMs < b.lastRequestMs;
        };
        Connection* idlest = nullptr;
        for (Connection& c : conns)
            if (c.fd >= 0 && (!idlest || idler(c, *idlest))) idlest = &c;
        if (!idlest) return;
        ++evicted;
        noteForSummary(idlest->peer, true);
        if (int64_t held = 0; log->should_log(spdlog::level::debug) && evictLines.allow(now, held))
            log->debug("{} closed to make room for a new client (limit {} clients){}", idlest->peer,
                       options.maxClients, LogLimiter::heldBackText(held));
        closeConnection(*idlest, "evicted");
    }

    void noteForSummary(const std::string& peer, bool evictedAtCap) {
        if (summaryAccepted == 0 && summaryEvicted == 0) summaryStartMs = nowMs();
        if (evictedAtCap) {
            ++summaryEvicted;
        } else {
            ++summaryAccepted;
            summaryLatestPeer = peer;
        }
    }

    // At info, once per period with connections in it: "N connections in the last 10 s, M closed at the cap".
    void logConnectionSummary(int64_t now, bool force) {
        if (summaryAccepted == 0 && summaryEvicted == 0) return;
        if (!force && now - summaryStartMs < options.connectionSummaryMs) return;
        log->info(
            "{} Modbus connection{} in the last {} s (the latest from {}), {} closed at the cap of {} "
            "clients to make room; {} connected now",
            summaryAccepted, summaryAccepted == 1 ? "" : "s",
            std::max<int64_t>(1, (now - summaryStartMs + 999) / 1000), summaryLatestPeer, summaryEvicted,
            options.maxClients, clientsNow.load());
        summaryAccepted = summaryEvicted = 0;
    }

    void run() {
        std::vector<pollfd> fds;
        while (!stopping.load()) {
            fds.clear();
            fds.push_back({wakeup.fd(), POLLIN, 0});
            int64_t now = nowMs();
            fds.push_back({now >= acceptPausedUntilMs ? listenFd : -1, POLLIN, 0});
            int64_t nextDeadline = now + 1000;
            if (summaryAccepted || summaryEvicted)
                nextDeadline = std::min(nextDeadline, summaryStartMs + options.connectionSummaryMs);
            if (acceptPausedUntilMs > now) nextDeadline = acceptPausedUntilMs;
            for (const Connection& c : conns) {
                // A connection waiting for a deferred answer is not read: its requests stay in the socket.
                fds.push_back(
                    {c.fd, static_cast<short>((c.waiting ? 0 : POLLIN) | (c.out.empty() ? 0 : POLLOUT)), 0});
                nextDeadline = std::min(nextDeadline, c.lastRequestMs + options.idleTimeoutMs);
            }
            const int timeout = static_cast<int>(std::clamp<int64_t>(nextDeadline - now, 0, 1000));
            if (::poll(fds.data(), fds.size(), timeout) < 0 && errno != EINTR) {
                log->error("poll failed: {}", std::strerror(errno));
                std::this_thread::sleep_for(std::chrono::milliseconds(10));
                continue;
            }
            if (fds[0].revents & POLLIN) wakeup.drain();
            if (stopping.load()) break;
            deliverLater();
            // fds[2 + i] belongs to conns[i]: new connections are appended only after this loop.
            for (size_t i = 0; i < conns.size(); ++i) {
                Connection& c = conns[i];
                const short ev = fds[2 + i].revents;
                if (c.fd < 0 || ev == 0) continue;
                if (ev & POLLOUT) {
                    if (!flush(c)) continue;
                }
                if (ev & (POLLIN | POLLHUP | POLLERR)) readFrom(c);
            }
            now = nowMs();
            for (Connection& c : conns) {
                if (c.fd >= 0 && now - c.lastRequestMs >= options.idleTimeoutMs) {
                    ++closedIdle;
                    log->debug("{} idle for {} ms", c.peer, now - c.lastRequestMs);
                    closeConnection(c, "idle");
                }
            }
            std::erase_if(conns, [](const Connection& c) { return c.fd < 0; });
            if (fds[1].revents & POLLIN) acceptAll();
            logConnectionSummary(nowMs(), false);
        }
        logConnectionSummary(nowMs(), true);
        for (Connection& c : conns) closeConnection(c, "server stopping");
        conns.clear();
    }
};

ModbusServer::ModbusServer(RegisterTable& table, const ModbusServerOptions& options)
    : impl_(std::make_unique<Impl>(table, options)) {}

ModbusServer::~ModbusServer() { stop(); }

void ModbusServer::onClientChange(std::function<void(const std::string& peer, bool connected)> callback) {
    impl_->onChange = std::move(callback);
}

std::string ModbusServer::start() {
    Impl& m = *impl_;
    if (m.thread.joinable()) return "modbus: server already started";
    const ModbusServerOptions& o = m.options;
    if (o.port < 0 || o.port > 65535) return "modbus: port " + std::to_string(o.port) + " is not 0..65535";
    if (o.unitId < 0 || o.unitId > 255)
        return "modbus: unit id " + std::to_string(o.unitId) + " is not 0..255";
    if (o.maxClients < 1) return "modbus: max clients must be at least 1";
    if (o.idleTimeoutMs < 1) return "modbus: idle timeout must be at least 1 ms";
    if (o.firstRequestGraceMs < 0 || o.connectionSummaryMs < 1)
        return "modbus: the first-request grace must be >= 0 ms and the connection summary period >= 1 ms";
    const std::string where = o.bindAddress + ":" + std::to_string(o.port);

    addrinfo hints{};
    hints.ai_socktype = SOCK_STREAM;
    hints.ai_flags = AI_PASSIVE | AI_NUMERICHOST | AI_NUMERICSERV;
    addrinfo* res = nullptr;
    if (getaddrinfo(o.bindAddress.c_str(), std::to_string(o.port).c_str(), &hints, &res) != 0 || !res)
        return "modbus: bind address '" + o.bindAddress + "' is not a numeric IPv4 or IPv6 address";
    const int fd = ::socket(res->ai_family, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (fd < 0) {
        freeaddrinfo(res);
        return "modbus: cannot create a socket: " + std::string(std::strerror(errno));
    }
    // A restart must not wait for the old connections' TIME_WAIT to expire.
    const int one = 1;
    setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    const int rc = ::bind(fd, res->ai_addr, res->ai_addrlen);
    const int bindErr = errno;
    freeaddrinfo(res);
    if (rc != 0) {
        ::close(fd);
        if (bindErr == EADDRINUSE)
            return "modbus: " + where +
                   " is in use (another hotgauged or Modbus server?): stop it or choose "
                   "another port (--modbus-bind ADDR:PORT)";
        if (bindErr == EACCES)
            return "modbus: no permission to bind " + where +
                   ": ports below 1024 need root or "
                   "CAP_NET_BIND_SERVICE (systemd: AmbientCapabilities=CAP_NET_BIND_SERVICE), or use a port "
                   ">= 1024";
        if (bindErr == EADDRNOTAVAIL)
            return "modbus: " + o.bindAddress +
                   " is not an address of this machine: use one of its interfaces' "
                   "addresses, 0.0.0.0 for all";
        return "modbus: cannot bind " + where + ": " + std::strerror(bindErr);
    }
    if (::listen(fd, 64) != 0) {
        const int e = errno;
        ::close(fd);
        return "modbus: cannot listen on " + where + ": " + std::strerror(e);
    }
    sockaddr_storage bound{};
    socklen_t len = sizeof bound;
    getsockname(fd, reinterpret_cast<sockaddr*>(&bound), &len);
    m.port = ntohs(bound.ss_family == AF_INET ? reinterpret_cast<sockaddr_in*>(&bound)->sin_port
                                              : reinterpret_cast<sockaddr_in6*>(&bound)->sin6_port);
    if (std::string err = m.wakeup.open(); !err.empty()) {
        ::close(fd);
        return "modbus: " + err;
    }
    m.listenFd = fd;
    m.stopping = false;
    {
        std::lock_guard<std::mutex> lock(m.mailbox->m);
        m.mailbox->wakeFd = m.wakeup.fd();
        m.mailbox->open = true;
    }
    m.log->info("serving Modbus TCP on {} (unit id {}, at most {} clients, idle timeout {} ms)",
                o.bindAddress + ":" + std::to_string(m.port.load()), o.unitId, o.maxClients, o.idleTimeoutMs);
    m.thread = std::thread([&m] {
        pthread_setname_np(pthread_self(), "hg-modbus");  // top -H, ps -L
        m.run();
    });
    return "";
}

void ModbusServer::stop() {
    Impl& m = *impl_;
    if (!m.thread.joinable()) return;
    stopPollingThread(m.thread, m.stopping, m.wakeup);
    {
        std::lock_guard<std::mutex> lock(m.mailbox->m);
        m.mailbox->open = false;
        m.mailbox->wakeFd = -1;
        m.mailbox->replies.clear();
    }
    ::close(m.listenFd);
    m.wakeup.close();
    m.listenFd = -1;
    m.log->info("Modbus TCP server on port {} stopped", m.port.load());
}

int ModbusServer::boundPort() const { return impl_->port.load(); }

ModbusServerStats ModbusServer::stats() const {
    const Impl& m = *impl_;
    ModbusServerStats s;
    s.clientsNow = m.clientsNow;
    s.accepted = m.accepted;
    s.closedIdle = m.closedIdle;
    s.evicted = m.evicted;
    s.requests = m.requests;
    s.exceptions = m.exceptions;
    s.malformed = m.malformed;
    s.wrongUnit = m.wrongUnit;
    s.closedOverflow = m.closedOverflow;
    s.closedByPeer = m.closedByPeer;
    s.badAddress = m.badAddress;
    s.badFunction = m.badFunction;
    s.badQuantity = m.badQuantity;
    s.refusedByHandler = m.refusedByHandler;
    return s;
}

}  // namespace hotgauge::io
