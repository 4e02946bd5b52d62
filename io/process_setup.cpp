// Start-up hygiene: /dev/null on closed standard descriptors, SIGPIPE ignored.
#include "io/process_setup.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>

namespace hotgauge::io {

int openDevNullOnClosedStdFds() {
    int opened = 0;
    for (int fd = 0; fd <= 2; ++fd) {
        if (::fcntl(fd, F_GETFD) >= 0 || errno != EBADF) continue;
        // open() takes the lowest free descriptor, which is `fd` while the ones below it are open.
        const int got = ::open("/dev/null", fd == 0 ? O_RDONLY : O_WRONLY);
        if (got < 0) return -1;
        if (got != fd) {
            ::dup2(got, fd);
            ::close(got);
        }
        ++opened;
    }
    return opened;
}

void ignoreSigpipe() {
    struct sigaction sa {};
    sa.sa_handler = SIG_IGN;
    sigemptyset(&sa.sa_mask);
    ::sigaction(SIGPIPE, &sa, nullptr);
}

}  // namespace hotgauge::io
