// Internal to core/fusion: run-time dispatch of hot loops to AVX-512 / AVX2+FMA clones.
#pragma once

// The project builds for baseline x86-64 (SSE2, no FMA) so the daemon runs on any x86-64 PC;
// the fusion kernels are float loops that run 2-4x faster with wider vectors and FMA. GCC
// compiles each marked function once per target and picks one at load time (ifunc), so the
// binary stays portable. Other compilers and architectures get the plain function, and so do
// the ThreadSanitizer builds: the ifunc resolvers run before the TSan runtime is set up and the
// process dies at start (test_pipeline segfaulted before main once the engine used these).
// Defined empty on the command line (-DHOTGAUGE_SIMD_CLONES=) together with -march, a build
// runs one target's code only: how docs/fusion.md measures what a PC without AVX-512 would run.
#ifndef HOTGAUGE_SIMD_CLONES
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && !defined(__SANITIZE_THREAD__)
#define HOTGAUGE_SIMD_CLONES __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#define HOTGAUGE_SIMD_WIDE_DISPATCH 1
#else
#define HOTGAUGE_SIMD_CLONES
#endif
#endif

// For a kernel written on generic vectors whose best width differs by target (the FFT's radix
// pass: 64 bytes on AVX-512, where 32 cost 3 % of the fusion; 32 bytes on AVX2, where GCC's
// split 64-byte vectors made the pass 1.8x slower): the AVX-512 build is a function marked
// HOTGAUGE_SIMD_WIDE, called when simdWideRunsHere(); the others go through the clones.
#ifndef HOTGAUGE_SIMD_WIDE_DISPATCH
#define HOTGAUGE_SIMD_WIDE_DISPATCH 0
#endif
#if HOTGAUGE_SIMD_WIDE_DISPATCH
#define HOTGAUGE_SIMD_WIDE __attribute__((target("arch=x86-64-v4")))
namespace hotgauge::fusion::detail {
inline bool simdWideRunsHere() {
    static const bool wide = (__builtin_cpu_init(), __builtin_cpu_supports("x86-64-v4") > 0);
    return wide;
}
}  // namespace hotgauge::fusion::detail
#endif
