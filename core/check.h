// HG_ASSERT: a state that would corrupt data if the program went on — a bug, never bad input
// (bad input is an error value with a clear message). In every build type, unlike assert(), which
// release builds drop: the condition, what it means, file and line go to stderr and the process
// aborts (the daemon is restarted by systemd; a core file shows where). Header-only, so that the
// libraries without OpenCV (the Modbus transport, the service) use it too.
#pragma once

#include <cstdio>
#include <cstdlib>

namespace hotgauge {

namespace detail {
inline const char* assertionLinePrefix = "";
}

// What the line starts with: the daemon sets its journal priority prefix ("<3>" under journald).
// Call before any thread starts; the text must outlive the program (a literal).
inline void setAssertionLinePrefix(const char* prefix) { detail::assertionLinePrefix = prefix ? prefix : ""; }

[[noreturn]] inline void assertionFailed(const char* condition, const char* meaning, const char* file,
                                         int line) {
    std::fprintf(stderr, "%sinternal error (a bug, please report it): %s:%d: %s (%s); aborting\n",
                 detail::assertionLinePrefix, file, line, meaning, condition);
    std::fflush(stderr);
    std::abort();
}

}  // namespace hotgauge

#define HG_ASSERT(condition, meaning)   \
    ((condition) ? static_cast<void>(0) \
                 : ::hotgauge::assertionFailed(#condition, meaning, __FILE__, __LINE__))
