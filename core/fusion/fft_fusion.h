// FFT fusion (the paper's Algorithm 2 on the mirrored extension, as tests/support/fft_fusion_reference.h does
// it with cv::dft) through FFTW real transforms, planned once per image size and reused.
#pragma once

#include <complex>
#include <memory>
#include <opencv2/core.hpp>
#include <span>
#include <string>

namespace hotgauge::fusion {

// How hard FFTW searches for a fast plan. Measure takes seconds on a 2.7K frame the first
// time; with wisdom imported (importFftWisdom) it is instant.
enum class FftPlanEffort { Estimate, Measure, Patient };

struct FftFusionOptions {
    int threads = 2;  // FFTW workers per transform, and whether the passes between use cv::parallel_for_
    FftPlanEffort effort = FftPlanEffort::Measure;
};

// Why a DCT: the DFT of the even (mirrored) extension [x | flip x] is, coefficient by
// coefficient, a fixed phase factor times the DCT-II of x (the factor is the same for both
// inputs and has modulus 1), and its unique half is exactly the DCT-II. So "keep the larger
// magnitude (with its phase)" on the mirrored DFT is "keep the larger |coefficient| (with its
// sign)" on the DCT-II, and the inverse DFT cropped back is the inverse DCT. Same result as
// the cv::dft reference (to float rounding), on a quarter of the samples and without the mirror copy.
//
// How: FFTW's own 2-D DCT (REDFT10) is ~2.3x slower than its real FFT of the same size, so the
// DCT-II is taken from one real FFT of the Makhoul-reordered image (even samples, then odd ones
// reversed, along both axes) and a twiddle per coefficient; selection and the way back run on
// the half spectra, and one inverse real FFT gives the fused image. A prime factor of 17..31 in
// the height (1520 = 80 * 19), which FFTW handles with a scalar generic codelet, is split off
// as one radix-p pass vectorised across the columns.
//
// Thread-bound: one fuser per thread. Construction plans (FFTW's planner is made thread-safe
// once per process, so fusers may be built on different threads); fuse() runs the stored
// plans on preallocated buffers and allocates nothing (but `fused` on its first call; with
// threads > 1, FFTW's worker pool now and then: tests/alloc checks one thread). FFTW
// starts `threads` workers of its own; the passes between transforms use cv::parallel_for_.
class FftFuser {
  public:
    FftFuser(cv::Size size, const FftFusionOptions& options);
    ~FftFuser();
    FftFuser(const FftFuser&) = delete;
    FftFuser& operator=(const FftFuser&) = delete;

    // a, b: CV_32F, the fuser's size. fused: CV_32F, same size. Returns "" or why not.
    [[nodiscard]] std::string fuse(const cv::Mat& a, const cv::Mat& b, cv::Mat& fused);

    [[nodiscard]] cv::Size size() const { return size_; }

  private:
    struct Impl;
    cv::Size size_;
    std::unique_ptr<Impl> impl_;
};

// FFTW wisdom (accumulated plans) as text, so a tool can store it and the next start-up plans
// in milliseconds. The core does no file I/O: callers read and write the text.
[[nodiscard]] std::string exportFftWisdom();
[[nodiscard]] bool importFftWisdom(const std::string& wisdom);  // false: not FFTW wisdom

namespace detail {
// Internal (the tests hold each build to the DFT's definition): one radix-p step (p odd, <= 31)
// of the column pass over p rows of len <= 64 complex values, forward (p-point DFT down each column, then the
// output row k times twiddle[k]) or inverse (the input row k times conj(twiddle[k]), then the
// backward DFT); cosT, sinT: cos and sin of 2 pi m / p. Built on 64-byte vectors for AVX-512 and
// 32-byte ones otherwise (core/fusion/simd_clones.h), widest first; the fuser runs the first
// that runs on this CPU.
using RadixBlock = void (*)(float* const* rows, int p, int len, const std::complex<float>* twiddle,
                            const float* cosT, const float* sinT, bool forward);
struct RadixBuild {
    const char* vectors;
    RadixBlock run;
    bool (*runsHere)();
};
std::span<const RadixBuild> radixBuilds();
}  // namespace detail

}  // namespace hotgauge::fusion
