// DWT fusion: wavedec2 of both inputs, per-band fusion rule, waverec2 (odd sizes trimmed the
// way MATLAB and PyWavelets trim them).
#include "study/dwt_fusion.h"

#include <cmath>
#include <vector>

#include "study/dwt_kernels.h"

namespace hotgauge::fusion {

struct DwtFuser::Impl {
    std::vector<Dwt2Bands> bands[2];  // per input, per level
    std::vector<cv::Size> inputSize;  // the level's input size (level 0: the image)
    cv::Mat recon[2];                 // ping-pong for the inverse
    detail::DwtWorkspace<float> ws;
};

DwtFuser::DwtFuser(cv::Size size, const DwtFusionOptions& options)
    : size_(size), opt_(options), impl_(std::make_unique<Impl>()) {
    CV_Assert(opt_.levels >= 1);
    // Size the pyramids now by transforming zeros once.
    cv::Mat z = cv::Mat::zeros(size, CV_32F), out;
    std::string err = fuse(z, z, out);
    CV_Assert(err.empty());
}

DwtFuser::~DwtFuser() = default;

std::string DwtFuser::fuse(const cv::Mat& a, const cv::Mat& b, cv::Mat& fused) {
    if (a.type() != CV_32F || b.type() != CV_32F) return "DWT fusion needs single-channel float images";
    if (a.size() != size_ || b.size() != size_) return "DWT fusion: image size differs from the fuser's";
    const WaveletFilters f = waveletFilters(opt_.wavelet);
    const int levels = opt_.levels;
    Impl& m = *impl_;
    for (auto& v : m.bands) v.resize(static_cast<size_t>(levels));
    m.inputSize.resize(static_cast<size_t>(levels));
    const cv::Mat* in[2] = {&a, &b};
    for (int k = 0; k < 2; ++k) {
        const cv::Mat* src = in[k];
        for (int l = 0; l < levels; ++l) {
            m.inputSize[static_cast<size_t>(l)] = src->size();
            detail::forwardLevel<float>(*src, f, opt_.boundary, m.bands[k][static_cast<size_t>(l)], m.ws);
            src = &m.bands[k][static_cast<size_t>(l)].cA;
        }
    }
    // Fusion rule, in place into input 0's pyramid.
    for (int l = 0; l < levels; ++l) {
        Dwt2Bands& A = m.bands[0][static_cast<size_t>(l)];
        const Dwt2Bands& B = m.bands[1][static_cast<size_t>(l)];
        for (int band = 0; band < 3; ++band) {
            cv::Mat& da = band == 0 ? A.cH : band == 1 ? A.cV : A.cD;
            const cv::Mat& db = band == 0 ? B.cH : band == 1 ? B.cV : B.cD;
            for (int y = 0; y < da.rows; ++y) {
                float* pa = da.ptr<float>(y);
                const float* pb = db.ptr<float>(y);
                for (int x = 0; x < da.cols; ++x) pa[x] = std::abs(pb[x]) > std::abs(pa[x]) ? pb[x] : pa[x];
            }
        }
    }
    {
        cv::Mat& ca = m.bands[0][static_cast<size_t>(levels - 1)].cA;
        const cv::Mat& cb = m.bands[1][static_cast<size_t>(levels - 1)].cA;
        for (int y = 0; y < ca.rows; ++y) {
            float* pa = ca.ptr<float>(y);
            const float* pb = cb.ptr<float>(y);
            for (int x = 0; x < ca.cols; ++x) pa[x] = 0.5f * (pa[x] + pb[x]);
        }
    }
    // Reconstruct from the coarsest level; each level's result, trimmed to that level's input
    // size, becomes the approximation band of the next finer level.
    for (int l = levels - 1; l >= 0; --l) {
        Dwt2Bands& A = m.bands[0][static_cast<size_t>(l)];
        cv::Mat& dst = l == 0 ? fused : m.recon[l % 2];
        detail::inverseLevel<float>(A, f, opt_.boundary, m.inputSize[static_cast<size_t>(l)], dst, m.ws);
        if (l > 0) std::swap(m.bands[0][static_cast<size_t>(l - 1)].cA, dst);
    }
    return {};
}

}  // namespace hotgauge::fusion
