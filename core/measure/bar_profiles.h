// Finding the bar in one camera image and locating both silhouette edges, to subpixel precision,
// along profiles across it.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/measure/edge_model.h"

namespace hotgauge::measure {

struct ProfileOptions {
    int coarseScale = 4;              // downsampling of the coarse search
    double minContrast = 0.08;        // bar minus background, fraction of full scale
    double minAreaFraction = 0.002;   // of the coarse image, for the bar's blob
    double spacingPx = 12.0;          // between profiles along the bar
    int maxProfiles = 160;
    double outsidePx = 7.0;           // edge window outside the silhouette
    double insidePx = 12.0;           // and inside (capped at half the width minus 2 sigma)
    double endMarginWidths = 1.0;     // no profiles within this many bar widths of a blob end (head)
    double sigmaGuessPx = 1.0;
    double clipLevel = 0.995;         // fraction of full scale at which samples are censored
    double maxEdgeDeviationPx = 0.6;  // from the robust line along each edge
    double maxResidualFactor = 4.0;   // fit residual vs the median of the profiles
};

struct EdgePoint {
    cv::Point2d px;     // on the silhouette, image (distorted) pixels
    double sigmaPx = 0;
    double residual = 0;
};

struct BarProfile {
    double alongPx = 0;         // position along the bar axis from the blob centre
    EdgePoint edge[2];          // edge[0] on the negative-normal side, edge[1] on the positive
    bool ok = false;
};

struct BarObservation {
    bool found = false;
    std::string why;            // when not found
    cv::Point2d centrePx;       // blob centre
    cv::Vec2d axisDir{1, 0};    // unit, along the bar in the image
    cv::Vec2d normalDir{0, 1};  // unit, across the bar
    double widthPx = 0;
    double backgroundLevel = 0, barLevel = 0;
    std::vector<BarProfile> profiles;  // all attempted; ok ones passed every check
    int okCount = 0;
};

// `image` is linear, CV_32F, scaled so 1.0 = sensor full scale. Reentrant.
[[nodiscard]] BarObservation observeBar(const cv::Mat& image, const ProfileOptions& options);

// Half the length of the profiles observeBar samples across a bar of this width: an image (or a
// band) must extend this far on both sides of the bar's centre line for its profiles to fit.
[[nodiscard]] double profileHalfLengthPx(double widthPx, const ProfileOptions& options);

// Normalises an 8/16-bit grey or colour frame to linear CV_32F in [0, 1] (gamma = the camera's
// response exponent; 1 for a linear machine-vision camera).
void toLinearFloat(const cv::Mat& frame, double gamma, cv::Mat& out);

}  // namespace hotgauge::measure
