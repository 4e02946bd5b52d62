// An eventfd that wakes a thread sleeping in poll(2) (stop, or work handed to it), and the stop
// of such a thread: flag, wake, join. The Modbus server and the push client share it.
//
// Thread-safe: signal() from any thread; the rest from the owner.
#pragma once

#include <sys/eventfd.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <string>
#include <thread>

namespace hotgauge::io {

class Wakeup {
  public:
    Wakeup() = default;
    ~Wakeup() { close(); }
    Wakeup(const Wakeup&) = delete;
    Wakeup& operator=(const Wakeup&) = delete;

    // "" or why no eventfd could be made.
    [[nodiscard]] std::string open() {
        close();
        fd_ = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
        return fd_ >= 0 ? std::string() : "cannot create an eventfd: " + std::string(std::strerror(errno));
    }
    void close() {
        if (fd_ >= 0) ::close(fd_);
        fd_ = -1;
    }
    // The poll(2) descriptor: readable once signalled, until drained.
    [[nodiscard]] int fd() const { return fd_; }
    void signal() const { signal(fd_); }
    // For a holder of the descriptor alone (a reply handed over from another thread).
    static void signal(int fd) {
        const std::uint64_t one = 1;
        if (fd >= 0) (void)!::write(fd, &one, sizeof one);
    }
    void drain() const {
        std::uint64_t v;
        if (fd_ >= 0) (void)!::read(fd_, &v, sizeof v);
    }

  private:
    int fd_ = -1;
};

// Stops a thread that polls `wakeup` and looks at `stopping`: sets the flag, wakes it, joins it.
inline void stopPollingThread(std::thread& thread, std::atomic<bool>& stopping, const Wakeup& wakeup) {
    if (!thread.joinable()) return;
    stopping = true;
    wakeup.signal();
    thread.join();
}

}  // namespace hotgauge::io
