// Subpixel location of one silhouette edge of a glowing bar by fitting a physical profile model.
//
// Why a model and not a gradient peak or a half-height threshold (PHYSICS.md): the bar's
// radiance rises like sqrt(depth) inside the silhouette (limb darkening), the optics blur the
// linear radiance, the pixel integrates it, and the sensor clips afterwards. A gradient peak
// or half-height crossing is pulled inwards by the sqrt rise and lies on clipped plateaus.
// The model here is exactly that chain for a straight edge:
//
//   I(x) = b0 + b1 (x - e) + [ a H(t) + k H(t) sqrt(t (D - t) / D) ] (*) G_sigma (*) box_1px
//   t = s (x - e),  s = +1 when the bar lies at larger x,  D = bar width in pixels (approx.)
//
// and samples at or above the clip level are left out (censored), not fitted.
// sqrt(t (D - t)) is the orthographic profile of a cylinder's emission cosine; it is expanded in
// powers t^(j+1/2) whose blurred, pixel-averaged shapes are universal functions of t / sigma
// (tabulated once), so a fit costs microseconds and stays unbiased on narrow bars.
#pragma once

#include <span>

namespace hotgauge::measure {

struct EdgeFitOptions {
    double sigmaGuessPx = 1.0;    // starting blur; also the fixed blur when the fit cannot see it
    bool fitSigma = true;         // false: keep sigma at sigmaGuessPx
    double clipLevel = 1e300;     // samples >= clipLevel are censored (saturated sensor)
    double barWidthPx = 0.0;      // D above; 0 = unknown (the 1/2D term is dropped)
    int maxIterations = 30;
    // Distance between samples along the profile (samples at x0 + i * pitch). A profile across a
    // turned bar that steps one whole pixel column (or row) per sample has pitch 1 / |cos|; the
    // pixel's box, projected on the profile, keeps the variance of a 1-px box at any angle.
    double samplePitchPx = 1.0;
};

struct EdgeFit {
    bool ok = false;
    double edgePx = 0.0;          // position of the silhouette along the profile
    double sigmaPx = 0.0;
    double stepLevel = 0.0;       // a: radiance jump at the edge (in image units)
    double limbSlope = 0.0;       // k
    double background = 0.0;      // b0 at the edge
    double rmsResidual = 0.0;     // over the samples used
    int samplesUsed = 0;
    int samplesClipped = 0;
};

// Fits one edge to samples[i] taken at positions x = x0 + i * samplePitchPx (pixels along the profile).
// `barSide` is +1 when the bar is at larger x than the edge, -1 otherwise; `edgeGuessPx` is a
// starting position within ~2 px of the edge.
[[nodiscard]] EdgeFit fitEdge(std::span<const float> samples, double x0, int barSide, double edgeGuessPx,
                              const EdgeFitOptions& options);

// The model itself (for tests and for renderers of profiles): the value at pixel centre x.
[[nodiscard]] double edgeModelValue(double x, double edgePx, int barSide, double sigmaPx, double b0, double b1,
                                    double a, double k, double barWidthPx);

}  // namespace hotgauge::measure
