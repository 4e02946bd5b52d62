// Method names and the method-agnostic Fuser.
#include "study/fusion_method.h"

namespace hotgauge::fusion {

const char* methodName(FusionMethod m) {
    switch (m) {
        case FusionMethod::Fft:
            return "fft";
        case FusionMethod::Dwt2:
            return "dwt2";
        case FusionMethod::Dwt4:
            return "dwt4";
        case FusionMethod::Dwt16:
            return "dwt16";
    }
    return "?";
}

const char* methodLabel(FusionMethod m) {
    switch (m) {
        case FusionMethod::Fft:
            return "FFT";
        case FusionMethod::Dwt2:
            return "DWT2";
        case FusionMethod::Dwt4:
            return "DWT4";
        case FusionMethod::Dwt16:
            return "DWT16";
    }
    return "?";
}

std::optional<FusionMethod> parseMethod(std::string_view name) {
    for (FusionMethod m : kFusionMethods)
        if (name == methodName(m)) return m;
    return std::nullopt;
}

Wavelet waveletOf(FusionMethod m) {
    switch (m) {
        case FusionMethod::Dwt2:
            return Wavelet::Db1;
        case FusionMethod::Dwt4:
            return Wavelet::Db2;
        default:
            return Wavelet::Db8;
    }
}

Fuser::Fuser(FusionMethod method, cv::Size size, const FuserOptions& options) : method_(method) {
    if (method == FusionMethod::Fft) {
        fft_ = std::make_unique<FftFuser>(size, options.fft);
    } else {
        DwtFusionOptions d;
        d.wavelet = waveletOf(method);
        d.levels = options.dwtLevels;
        d.boundary = options.dwtBoundary;
        dwt_ = std::make_unique<DwtFuser>(size, d);
    }
}

std::string Fuser::fuse(const cv::Mat& a, const cv::Mat& b, cv::Mat& fused) {
    return fft_ ? fft_->fuse(a, b, fused) : dwt_->fuse(a, b, fused);
}

}  // namespace hotgauge::fusion
