// Allocator settings and memory figures for a process that must keep its resident memory flat for
// months.
#pragma once

namespace hotgauge::pipeline {

// glibc malloc, tuned once at start (before the stage threads): a fixed mmap threshold, so the
// per-pair buffers above it (OpenCV's DFT scratch, band images) are returned to the system when
// freed instead of raising the dynamic threshold and settling, fragmented, in the heap; and few
// arenas, so seven threads do not each grow their own heap to its peak. Measured by
// bench_pipeline (resident memory over a run after warm-up).
void tuneAllocatorForSteadyState();

// Where this process's memory is, in MiB: resident (VmRSS, of which anonymous RssAnon), and
// glibc malloc's view (mallinfo2): bytes handed out by malloc and still in use, bytes held by its
// heaps (in use + free but not returned) and bytes in mmap'd chunks. A resident figure that grows
// while `heapInUse` stays put is the allocator's (fragmentation, arenas); one that grows with it is
// a leak or an unbounded container.
struct MemoryFigures {
    double rss = 0, rssAnon = 0;
    double heapInUse = 0, heapHeld = 0, heapMmapped = 0;
};
[[nodiscard]] MemoryFigures memoryFigures();

}  // namespace hotgauge::pipeline
