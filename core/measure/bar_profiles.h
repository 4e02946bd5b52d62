// Finding the bar in one camera image and locating both silhouette edges, to subpixel precision,
// along profiles across it.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/measure/edge_model.h"

namespace hotgauge::measure {

struct ProfileOptions {
    int coarseScale = 4;             // downsampling of the coarse search
    double minContrast = 0.08;       // bar minus background, fraction of full scale
    double minAreaFraction = 0.002;  // of the coarse image, for the bar's blob
    double spacingPx = 12.0;         // between profiles along the bar
    int maxProfiles = 160;
    double outsidePx = 7.0;  // edge window outside the silhouette
    double insidePx = 12.0;  // and inside (capped at half the width minus 2 sigma)
    // Separate edge fits need at least this much of the plateau inside each edge (half the width
    // minus 2 sigma + 1 px); a narrower bar is fitted whole, both edges in one model
    // (fitBarProfile). 2.5: whole below 7 px at sigma 1 (separate fits: 0.05 mm RMS on 8 px,
    // biased on 5.7 px; the whole fit cost 0.2 mm on 8 px against the renderer's old blur order,
    // not re-measured since). 0 = never.
    double minSeparateInsidePx = 2.5;
    // The blur of a bar fitted whole. false: sigmaGuessPx, the lens blur as configured (as for a
    // saturated edge); true: the one the bar's own profiles agree on (a weighted median of their
    // fits). A thin bar fixes its blur only loosely: on a 6-px render the edges come out within
    // 0.02 px without noise but 0.07 px inwards with 8-bit noise (the shared blur biased by it),
    // tests/core/test_synth_edges.cpp.
    bool thinBarFitsBlur = false;
    double endMarginWidths = 1.0;  // no profiles within this many bar widths of a blob end (head)
    double sigmaGuessPx = 1.0;
    double clipLevel = 0.995;         // fraction of full scale at which samples are censored
    double maxEdgeDeviationPx = 0.6;  // from the robust line along each edge
    double maxResidualFactor = 4.0;   // fit residual vs the median of the profiles
    bool searchAroundWindow = true;   // with a window: the coarse search only near it
};

struct EdgePoint {
    cv::Point2d px;              // on the silhouette, image (distorted) pixels
    double positionSigmaPx = 0;  // standard uncertainty of px along the profile (the edge fit's)
    double sigmaPx = 0;
    double residual = 0;
};

struct BarProfile {
    double alongPx = 0;          // position along the bar axis from the blob centre
    EdgePoint edge[2];           // edge[0] on the negative-normal side, edge[1] on the positive
    double edgeCorrelation = 0;  // of the two edges' position errors (0: fitted apart)
    bool ok = false;
};

struct BarObservation {
    bool found = false;
    const char* why = "";       // when not found: a literal (nothing to allocate per frame)
    cv::Point2d centrePx;       // blob centre
    cv::Vec2d axisDir{1, 0};    // unit, along the bar in the image
    cv::Vec2d normalDir{0, 1};  // unit, across the bar
    double widthPx = 0;
    double backgroundLevel = 0, barLevel = 0;
    std::vector<BarProfile> profiles;  // all attempted; ok ones passed every check
    int okCount = 0;
};

// The part of the bar worth profiling: the measuring section's neighbourhood. Fitting edges all
// along a bar that fills the frame costs most of a pair's time and the engine uses only the
// profiles near the section.
struct ProfileWindow {
    cv::Point2d centrePx;       // its projection on the bar's image axis is the window's centre
    double halfLengthPx = 0.0;  // along the axis; <= 0: the whole bar
    int minProfiles = 40;       // the spacing shrinks (down to 2 px) so this many fit in the window
    // The coarse search's region; empty: a square around centrePx reaching past the window's
    // ends. The engine narrows it to the band around the bar of the previous pair.
    cv::Rect searchPx;
};

// A frame and how to read it as linear radiance: CV_32F already linear (1.0 = full scale), or a
// single-channel 8/16-bit frame with a table (256 or 65536 entries) from raw value to linear.
// Sampling through the table avoids converting whole frames that only a few profiles are read from.
struct LinearView {
    cv::Mat image;
    const float* lut = nullptr;  // required for CV_8U / CV_16U
};

// One 8-connected blob of a mask: its label, pixel count and bounding box.
struct Blob {
    int label = 0;  // 0: none
    int area = 0;
    cv::Rect box;
};

// The largest 8-connected blob of the non-zero pixels of `mask` (CV_8U), as the largest label of
// cv::connectedComponentsWithStats, without its heap (a union-find table and the stats rows,
// allocated per call). `labels` (CV_32S, the mask's size, e.g. a view) gets 0 for the background
// and 1.. for the blobs in the raster order of their first pixels; of blobs of equal largest area
// the first wins (OpenCV numbers its blobs by 2x2 blocks, so on such a tie it may pick another).
// `parents`, `blobs`: working tables, kept by the caller for their capacity.
Blob largestBlob(const cv::Mat& mask, cv::Mat& labels, std::vector<int>& parents, std::vector<Blob>& blobs);

// An edge window a quarter or more clipped, kept until the bar's blur is known (bar_profiles.cpp,
// fitClippedEdges): its samples and floors at `offset` in ProfileScratch's clipped buffers.
struct ClippedEdgeWindow {
    size_t profile = 0;  // index in BarObservation::profiles
    int side = 0;        // 0: edge[0], 1: edge[1]
    size_t offset = 0, length = 0;
    double x0 = 0, guessPx = 0;
    cv::Point2d centrePx;
    EdgeFitOptions options;
};

// observeBar's working buffers, for a caller that observes frame after frame: kept, they keep
// their capacity and a steady stream of frames allocates none of them again.
struct ProfileScratch {
    cv::Mat raw, coarse, mask, labels;  // the coarse search (crops grow only)
    std::vector<int> blobParents;       // largestBlob's tables
    std::vector<Blob> blobs;
    std::vector<float> samples, floors, sorted;   // one profile, its censored floors; a percentile's copy
    std::vector<ClippedEdgeWindow> clippedEdges;  // kept for the bar's shared blur
    std::vector<float> clippedSamples, clippedFloors;
    std::vector<double> edgeBlurs;  // the unclipped edges' fitted blurs
    std::vector<int> histogram;
    std::vector<double> residuals, offsets, deviations, medianCopy;
};

// Reentrant. `out` is overwritten (its profiles keep their capacity).
void observeBar(const LinearView& view, const ProfileOptions& options, const ProfileWindow* window,
                BarObservation& out, ProfileScratch& scratch);
// The same with buffers of its own, for a one-off observation.
[[nodiscard]] BarObservation observeBar(const LinearView& view, const ProfileOptions& options,
                                        const ProfileWindow* window = nullptr);
// `image` is linear, CV_32F, scaled so 1.0 = sensor full scale.
[[nodiscard]] inline BarObservation observeBar(const cv::Mat& image, const ProfileOptions& options) {
    return observeBar(LinearView{image, nullptr}, options, nullptr);
}

// Half the length of the profiles observeBar samples across a bar of this width: an image (or a
// band) must extend this far on both sides of the bar's centre line for its profiles to fit.
[[nodiscard]] double profileHalfLengthPx(double widthPx, const ProfileOptions& options);

// Normalises an 8/16-bit grey or colour frame to linear CV_32F in [0, 1] (gamma = the camera's
// response exponent; 1 for a linear machine-vision camera).
void toLinearFloat(const cv::Mat& frame, double gamma, cv::Mat& out);

// The table toLinearFloat applies, for 8-bit (256 entries) or 16-bit (65536) frames.
[[nodiscard]] std::vector<float> linearisationTable(int depth, double gamma);

// `roi` of a view as linear CV_32F (the roi must lie inside the image).
void linearRoi(const LinearView& view, const cv::Rect& roi, cv::Mat& out);

}  // namespace hotgauge::measure
