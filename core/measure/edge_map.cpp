// Structured-forest edge maps and subpixel peaks along profiles.
#include "core/measure/edge_map.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <opencv2/ximgproc/structured_edge_detection.hpp>
#include <vector>

namespace hotgauge::measure {

namespace {

class StructuredForestDetector final : public EdgeMapDetector {
  public:
    explicit StructuredForestDetector(cv::Ptr<cv::ximgproc::StructuredEdgeDetection> f)
        : forest_(std::move(f)) {}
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
    const double a = s[static_cast<size_t>(best - 1)], b = s[static_cast<size_t>(best)],
                 c = s[static_cast<size_t>(best + 1)];
    const double den = a - 2 * b + c;
    if (!(den < 0)) return std::nullopt;  // flat or not a maximum
    return x0 + best + 0.5 * (a - c) / den;
}

void relocateEdgesOnMap(BarObservation& obs, const cv::Mat& strength, double searchPx) {
    CV_Assert(strength.type() == CV_32F);
    const int half = std::max(2, static_cast<int>(std::ceil(searchPx)) + 1);
    std::vector<float> s(static_cast<size_t>(2 * half + 1));
    obs.okCount = 0;
    for (BarProfile& p : obs.profiles) {
        if (!p.ok) continue;
        for (int side = 0; side < 2 && p.ok; ++side) {
            const cv::Point2d e = p.edge[side].px;
            for (int j = -half; j <= half && p.ok; ++j) {
                const double x = e.x + j * obs.normalDir[0], y = e.y + j * obs.normalDir[1];
                const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
                if (x0 < 0 || y0 < 0 || x0 + 1 >= strength.cols || y0 + 1 >= strength.rows) {
                    p.ok = false;
                    break;
                }
                const float fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
                const float* r0 = strength.ptr<float>(y0) + x0;
                const float* r1 = strength.ptr<float>(y0 + 1) + x0;
                s[static_cast<size_t>(j + half)] =
                    (1 - fy) * ((1 - fx) * r0[0] + fx * r0[1]) + fy * ((1 - fx) * r1[0] + fx * r1[1]);
            }
            if (!p.ok) break;
            const std::optional<double> peak = edgeMapPeak(s, -half, 0.0, searchPx);
            if (!peak) {
                p.ok = false;
                break;
            }
            p.edge[side].px = e + cv::Point2d(*peak * obs.normalDir[0], *peak * obs.normalDir[1]);
        }
        obs.okCount += p.ok ? 1 : 0;
    }
    obs.found = obs.okCount > 0;
    if (!obs.found) obs.why = "no profile has an edge-map peak near both fitted edges";
}

}  // namespace hotgauge::measure
