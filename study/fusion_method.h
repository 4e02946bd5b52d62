// The fusion methods compared (the paper's FFT, DWT2, DWT4, DWT16), their names, and one
// fuser object that runs any of them on a fixed image size.
#pragma once

#include <array>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <string_view>

#include "core/fusion/fft_fusion.h"
#include "study/dwt_fusion.h"

namespace hotgauge::fusion {

enum class FusionMethod { Fft, Dwt2, Dwt4, Dwt16 };

inline constexpr std::array<FusionMethod, 4> kFusionMethods = {FusionMethod::Fft, FusionMethod::Dwt2,
                                                               FusionMethod::Dwt4, FusionMethod::Dwt16};

[[nodiscard]] const char* methodName(FusionMethod m);   // "fft", "dwt2", "dwt4", "dwt16"
[[nodiscard]] const char* methodLabel(FusionMethod m);  // "FFT", "DWT2", ... (the paper's)
[[nodiscard]] std::optional<FusionMethod> parseMethod(std::string_view name);
[[nodiscard]] Wavelet waveletOf(FusionMethod m);  // Dwt2 -> Db1, Dwt4 -> Db2, Dwt16 -> Db8

struct FuserOptions {
    FftFusionOptions fft;
    int dwtLevels = 3;
    DwtBoundary dwtBoundary = DwtBoundary::Symmetric;
};

// Thread-bound; built once per method and size (FFTW plans, DWT pyramids).
class Fuser {
  public:
    Fuser(FusionMethod method, cv::Size size, const FuserOptions& options);
    [[nodiscard]] std::string fuse(const cv::Mat& a, const cv::Mat& b, cv::Mat& fused);
    [[nodiscard]] FusionMethod method() const { return method_; }

  private:
    FusionMethod method_;
    std::unique_ptr<FftFuser> fft_;
    std::unique_ptr<DwtFuser> dwt_;
};

}  // namespace hotgauge::fusion
