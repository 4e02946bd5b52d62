// Process-wide start-up hygiene for hotgauged and hotgauge: the standard descriptors and SIGPIPE.
#pragma once

namespace hotgauge::io {

// Opens /dev/null on each of fds 0, 1 and 2 that is closed, so that no file or socket opened later
// takes one of them (a listening socket on fd 2 would receive the log lines, an accepted client
// on fd 1 the program's output). Call first thing in main, before anything opens a descriptor.
// Returns how many were opened; -1 when /dev/null cannot be opened (then nothing can be done).
int openDevNullOnClosedStdFds();

// A closed stderr pipe (`hotgauged ... | head`) or a client gone mid-send must cost a failed write
// (EPIPE), not the process: SIGPIPE ignored process-wide (it is inherited by threads started later;
// sockets also send with MSG_NOSIGNAL).
void ignoreSigpipe();

}  // namespace hotgauge::io
