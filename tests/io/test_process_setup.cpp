// Start-up hygiene (io/process_setup.h) in a child process started with fds 1 and 2 closed, and
// with a SIGPIPE-raising write.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <csignal>
#include <cstring>
#include <filesystem>

#include "io/process_setup.h"
#include "tests/support/child_process.h"

namespace hotgauge::io {
namespace {

using testsupport::inChild;

bool isDevNull(int fd) {
    std::error_code ec;
    return std::filesystem::read_symlink("/proc/self/fd/" + std::to_string(fd), ec) == "/dev/null";
}

TEST(ProcessSetup, ClosedStandardDescriptorsGetDevNullAndNothingElseTakesThem) {
    EXPECT_EQ(inChild([] {
                  ::close(1);
                  ::close(2);
                  if (openDevNullOnClosedStdFds() != 2) return 10;
                  if (!isDevNull(1) || !isDevNull(2)) return 11;
                  const int fd = ::open("/proc/self/status", O_RDONLY);  // the next file opened
                  return fd > 2 ? 0 : 12;
              }),
              0);
    // Open ones are left alone.
    EXPECT_EQ(inChild([] { return openDevNullOnClosedStdFds() == 0 && !isDevNull(2) ? 0 : 13; }), 0);
}

TEST(ProcessSetup, AWriteIntoAClosedPipeFailsWithEpipeInsteadOfKilling) {
    const auto writeIntoClosedPipe = [](bool ignore) {
        return inChild([ignore] {
            if (ignore) ignoreSigpipe();
            int p[2];
            if (::pipe(p) != 0) return 20;
            ::close(p[0]);
            return ::write(p[1], "x", 1) < 0 && errno == EPIPE ? 0 : 21;
        });
    };
    EXPECT_EQ(writeIntoClosedPipe(false), 1000 + SIGPIPE);  // what the daemon died of
    EXPECT_EQ(writeIntoClosedPipe(true), 0);
}

}  // namespace
}  // namespace hotgauge::io
