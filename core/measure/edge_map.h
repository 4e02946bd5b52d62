// Edge-strength maps for the paper's edge step: OpenCV's structured random forest
// (ximgproc::StructuredEdgeDetection) when a trained model is configured, and the subpixel
// peak of such a map along a profile. The default measurement needs neither (edge_model.h).
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <span>

#include "core/measure/bar_profiles.h"

namespace cv::ximgproc {
class StructuredEdgeDetection;
}

namespace hotgauge::measure {

// Thread-safe: edgeMap() may be called from several threads at once.
class EdgeMapDetector {
  public:
    virtual ~EdgeMapDetector() = default;
    // `linear`: CV_32F in [0, 1]. `strength`: CV_32F, same size, larger on edges.
    virtual void edgeMap(const cv::Mat& linear, cv::Mat& strength) const = 0;
};

// Wraps a loaded forest (io/srf_model.h loads the file).
[[nodiscard]] std::shared_ptr<const EdgeMapDetector> makeStructuredForestDetector(
    cv::Ptr<cv::ximgproc::StructuredEdgeDetection> forest);

// The position (in profile coordinates x0 + i) of the strongest edge response within
// +-searchPx of guessPx, refined by a parabola through the peak and its two neighbours.
// Empty when the peak sits on the window's border (no interior maximum) or the map is flat.
[[nodiscard]] std::optional<double> edgeMapPeak(std::span<const float> strength, double x0, double guessPx,
                                                double searchPx);

// Moves both edges of every clean profile of `obs` to the strongest response of `strength` (an
// edge map of the image obs was observed in) along the profile's normal within +-searchPx; a
// profile whose map has no interior peak there is no longer clean.
void relocateEdgesOnMap(BarObservation& obs, const cv::Mat& strength, double searchPx);

}  // namespace hotgauge::measure
