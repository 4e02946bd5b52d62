// glibc's malloc family interposed, for counting heap allocations (tests/alloc, bench_pipeline):
// an executable's own definitions win over libc's for every library in the process, and each
// forwards to glibc's internal entry points after calling hotgauge::testsupport::onHeapAllocation(),
// which the including executable defines. Include in exactly one source file of the executable,
// and never in a sanitizer build (its runtime owns malloc).
#pragma once

#include <cerrno>
#include <cstddef>

namespace hotgauge::testsupport {
void onHeapAllocation();  // called on every allocation, from any thread; must not allocate
}  // namespace hotgauge::testsupport

extern "C" {
void* __libc_malloc(size_t);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
void* __libc_memalign(size_t, size_t);
void* malloc(size_t n) { return hotgauge::testsupport::onHeapAllocation(), __libc_malloc(n); }
void* calloc(size_t k, size_t n) { return hotgauge::testsupport::onHeapAllocation(), __libc_calloc(k, n); }
void* realloc(void* p, size_t n) { return hotgauge::testsupport::onHeapAllocation(), __libc_realloc(p, n); }
void* memalign(size_t a, size_t n) {
    return hotgauge::testsupport::onHeapAllocation(), __libc_memalign(a, n);
}
void* aligned_alloc(size_t a, size_t n) {
    return hotgauge::testsupport::onHeapAllocation(), __libc_memalign(a, n);
}
int posix_memalign(void** out, size_t a, size_t n) {
    hotgauge::testsupport::onHeapAllocation();
    void* p = __libc_memalign(a, n);
    if (!p && n) return ENOMEM;
    *out = p;
    return 0;
}
}
