// TCP on 127.0.0.1 for the tests that serve or reach a port: a free port, a connection, a probe.
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdint>

namespace hotgauge::testsupport {

// A TCP port on 127.0.0.1 nobody listens on now (probed by binding it), different per process
// (ctest runs cases side by side).
inline int freeLoopbackPort() {
    for (int p = 20000 + static_cast<int>(::getpid() % 20000);; p = p >= 60000 ? 20000 : p + 7) {
        const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
        sockaddr_in a{};
        a.sin_family = AF_INET;
        a.sin_port = htons(static_cast<std::uint16_t>(p));
        a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
        const bool ok = ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
        ::close(fd);
        if (ok) return p;
    }
}

// A connected socket to 127.0.0.1:port, or -1.
inline int connectLoopback(int port) {
    const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
        ::close(fd);
        return -1;
    }
    return fd;
}

// Whether something accepts a connection on 127.0.0.1:port now.
inline bool loopbackPortAnswers(int port) {
    const int fd = connectLoopback(port);
    if (fd >= 0) ::close(fd);
    return fd >= 0;
}

}  // namespace hotgauge::testsupport
