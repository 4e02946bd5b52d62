// Structured-forest edge maps and subpixel peaks along profiles.
#include "core/measure/edge_map.h"

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <opencv2/ximgproc/structured_edge_detection.hpp>

namespace hotgauge::measure {

namespace {

class StructuredForestDetector final : public EdgeMapDetector {
public:
    explicit StructuredForestDetector(cv::Ptr<cv::ximgproc::StructuredEdgeDetection> f) : forest_(std::move(f)) {}
    void edgeMap(const cv::Mat& linear, cv::Mat& strength) const override {
        // The forest was trained on colour photographs: three channels, float in [0, 1].
        cv::Mat rgb;
        cv::cvtColor(linear, rgb, cv::COLOR_GRAY2RGB);
        forest_->detectEdges(rgb, strength);
    }

private:
    cv::Ptr<cv::ximgproc::StructuredEdgeDetection> forest_;
};

}  // namespace

std::shared_ptr<const EdgeMapDetector> makeStructuredForestDetector(
    cv::Ptr<cv::ximgproc::StructuredEdgeDetection> forest) {
    return std::make_shared<StructuredForestDetector>(std::move(forest));
}

std::optional<double> edgeMapPeak(std::span<const float> s, double x0, double guessPx, double searchPx) {
    const int n = static_cast<int>(s.size());
    const int lo = std::max(0, static_cast<int>(std::floor(guessPx - searchPx - x0)));
    const int hi = std::min(n - 1, static_cast<int>(std::ceil(guessPx + searchPx - x0)));
    if (hi - lo < 2) return std::nullopt;
    int best = lo;
    for (int i = lo; i <= hi; ++i)
        if (s[static_cast<size_t>(i)] > s[static_cast<size_t>(best)]) best = i;
    if (best == lo || best == hi) return std::nullopt;
    const double a = s[static_cast<size_t>(best - 1)], b = s[static_cast<size_t>(best)], c = s[static_cast<size_t>(best + 1)];
    const double den = a - 2 * b + c;
    if (!(den < 0)) return std::nullopt;  // flat or not a maximum
    return x0 + best + 0.5 * (a - c) / den;
}

}  // namespace hotgauge::measure
