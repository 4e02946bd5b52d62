// FFT fusion on FFTW's 2-D DCT-II / DCT-III (REDFT10 / REDFT01) in single precision.
#include "core/fusion/fft_fusion.h"

#include <fftw3.h>

#include <cmath>
#include <cstdlib>
#include <mutex>

namespace hotgauge::fusion {

namespace {

// FFTW's global set-up: threads support and a thread-safe planner, once per process.
void initFftw() {
    static std::once_flag once;
    std::call_once(once, [] {
        fftwf_init_threads();
        fftwf_make_planner_thread_safe();
    });
}

unsigned flagsOf(FftPlanEffort e) {
    switch (e) {
        case FftPlanEffort::Estimate: return FFTW_ESTIMATE;
        case FftPlanEffort::Measure: return FFTW_MEASURE;
        case FftPlanEffort::Patient: return FFTW_PATIENT;
    }
    return FFTW_MEASURE;
}

}  // namespace

struct FftFuser::Impl {
    float* a = nullptr;
    float* b = nullptr;
    fftwf_plan forward = nullptr;  // in place on a; run on b through the new-array interface
    fftwf_plan inverse = nullptr;  // in place on a
    ~Impl() {
        if (forward) fftwf_destroy_plan(forward);
        if (inverse) fftwf_destroy_plan(inverse);
        fftwf_free(a);
        fftwf_free(b);
    }
};

FftFuser::FftFuser(cv::Size size, const FftFusionOptions& options) : size_(size), impl_(std::make_unique<Impl>()) {
    CV_Assert(size.width > 0 && size.height > 0);
    initFftw();
    const size_t n = static_cast<size_t>(size.width) * static_cast<size_t>(size.height);
    impl_->a = fftwf_alloc_real(n);
    impl_->b = fftwf_alloc_real(n);
    CV_Assert(impl_->a && impl_->b);
    fftwf_plan_with_nthreads(std::max(1, options.threads));
    const unsigned flags = flagsOf(options.effort);
    impl_->forward = fftwf_plan_r2r_2d(size.height, size.width, impl_->a, impl_->a, FFTW_REDFT10, FFTW_REDFT10, flags);
    impl_->inverse = fftwf_plan_r2r_2d(size.height, size.width, impl_->a, impl_->a, FFTW_REDFT01, FFTW_REDFT01, flags);
    CV_Assert(impl_->forward && impl_->inverse);
}

FftFuser::~FftFuser() = default;

std::string FftFuser::fuse(const cv::Mat& a, const cv::Mat& b, cv::Mat& fused) {
    if (a.type() != CV_32F || b.type() != CV_32F) return "FFT fusion needs single-channel float images";
    if (a.size() != size_ || b.size() != size_) return "FFT fusion: image size differs from the fuser's";
    const int W = size_.width, H = size_.height;
    float* ba = impl_->a;
    float* bb = impl_->b;
    for (int y = 0; y < H; ++y) {
        std::copy(a.ptr<float>(y), a.ptr<float>(y) + W, ba + static_cast<size_t>(y) * W);
        std::copy(b.ptr<float>(y), b.ptr<float>(y) + W, bb + static_cast<size_t>(y) * W);
    }
    fftwf_execute(impl_->forward);
    fftwf_execute_r2r(impl_->forward, bb, bb);
    const size_t n = static_cast<size_t>(W) * static_cast<size_t>(H);
    // Ties keep a, as measure::fuseFft does.
    for (size_t i = 0; i < n; ++i) ba[i] = std::abs(bb[i]) > std::abs(ba[i]) ? bb[i] : ba[i];
    fftwf_execute(impl_->inverse);
    // REDFT10 followed by REDFT01 multiplies by 2N along each axis.
    const float scale = 1.0f / (4.0f * static_cast<float>(W) * static_cast<float>(H));
    fused.create(size_, CV_32F);
    for (int y = 0; y < H; ++y) {
        const float* s = ba + static_cast<size_t>(y) * W;
        float* d = fused.ptr<float>(y);
        for (int x = 0; x < W; ++x) d[x] = s[x] * scale;
    }
    return {};
}

std::string exportFftWisdom() {
    initFftw();
    char* s = fftwf_export_wisdom_to_string();
    if (!s) return {};
    std::string out(s);
    std::free(s);  // the FFTW manual: "deallocated by the caller" with free()
    return out;
}

bool importFftWisdom(const std::string& wisdom) {
    initFftw();
    return fftwf_import_wisdom_from_string(wisdom.c_str()) != 0;
}

}  // namespace hotgauge::fusion
