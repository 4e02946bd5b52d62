// glibc allocator settings and memory figures for the daemon.
#include "pipeline/memory.h"

#include <malloc.h>

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>

namespace hotgauge::pipeline {

void tuneAllocatorForSteadyState() {
    mallopt(M_MMAP_THRESHOLD, 256 * 1024);
    mallopt(M_TRIM_THRESHOLD, 1024 * 1024);
    mallopt(M_ARENA_MAX, 2);
}

MemoryFigures memoryFigures() {
    constexpr double kMiB = 1024.0 * 1024.0;
    MemoryFigures m;
    std::ifstream in("/proc/self/status");
    std::string line;
    while (std::getline(in, line)) {
        if (line.rfind("VmRSS:", 0) == 0)
            m.rss = std::atof(line.c_str() + 6) / 1024.0;
        else if (line.rfind("RssAnon:", 0) == 0)
            m.rssAnon = std::atof(line.c_str() + 8) / 1024.0;
    }
    const struct mallinfo2 mi = mallinfo2();
    m.heapInUse = static_cast<double>(mi.uordblks + mi.hblkhd) / kMiB;
    m.heapHeld = static_cast<double>(mi.arena) / kMiB;
    m.heapMmapped = static_cast<double>(mi.hblkhd) / kMiB;
    return m;
}

}  // namespace hotgauge::pipeline
