// Subpixel location of one silhouette edge of a glowing bar by fitting a physical profile model.
//
// Why a model and not a gradient peak or a half-height threshold (docs/physics.md, "Limb darkening"
// and "Blur, pixel, clip"): the bar's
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

#include <cstddef>
#include <span>

namespace hotgauge::measure {

struct EdgeFitOptions {
    double sigmaGuessPx = 1.0;  // starting blur; also the fixed blur when the fit cannot see it
    bool fitSigma = true;       // false: keep sigma at sigmaGuessPx
    double clipLevel = 1e300;   // samples >= clipLevel are censored (saturated sensor)
    double barWidthPx = 0.0;    // D above; 0 = unknown (the 1/2D term is dropped)
    int maxIterations = 30;
    // Distance between samples along the profile (samples at x0 + i * pitch). A profile across a
    // turned bar that steps one whole pixel column (or row) per sample has pitch 1 / |cos|; the
    // pixel's box, projected on the profile, keeps the variance of a 1-px box at any angle.
    double samplePitchPx = 1.0;
};

// Whether a window with `clipped` of its `samples` censored hides its blur: from a quarter on, the
// clip hides the top of the step, blur and step height trade off, and the blur is held (the bar's
// shared one, bar_profiles.cpp) instead of fitted.
[[nodiscard]] constexpr bool clipHidesBlur(std::size_t clipped, std::size_t samples) {
    return clipped * 4 >= samples;
}

struct EdgeFit {
    bool ok = false;
    double edgePx = 0.0;  // position of the silhouette along the profile
    // Its standard uncertainty from the fit: the residuals' scatter through the cost's curvature
    // (the clipped samples that hold the model up count; the censored rest do not).
    double edgeSigmaPx = 0.0;
    double sigmaPx = 0.0;
    double stepLevel = 0.0;    // a: radiance jump at the edge (in image units)
    double limbSlope = 0.0;    // k
    double background = 0.0;   // b0 at the edge
    double rmsResidual = 0.0;  // over the samples used
    int samplesUsed = 0;
    int samplesClipped = 0;
};

// Fits one edge to samples[i] taken at positions x = x0 + i * samplePitchPx (pixels along the profile).
// `barSide` is +1 when the bar is at larger x than the edge, -1 otherwise; `edgeGuessPx` is a
// starting position within ~2 px of the edge.
// `censoredFloors` (empty, or one per sample): for a censored sample (>= clipLevel), the least
// blurred radiance it vouches for, at most the clip level. A sample interpolated between a
// clipped pixel and unclipped ones says only that the clipped pixel reached the clip: its floor is
// the interpolation with the clipped pixels at the clip level (bar_profiles.cpp). Empty: the
// clip level for every censored sample (a sample read from one pixel).
[[nodiscard]] EdgeFit fitEdge(std::span<const float> samples, double x0, int barSide, double edgeGuessPx,
                              const EdgeFitOptions& options, std::span<const float> censoredFloors = {});

// The model itself (for tests and for renderers of profiles): the value at pixel centre x.
[[nodiscard]] double edgeModelValue(double x, double edgePx, int barSide, double sigmaPx, double b0,
                                    double b1, double a, double k, double barWidthPx);

// ---- Both edges of a thin bar at once ---------------------------------------------------------
// A bar only a few pixels wide leaves no room for two separate edge windows: each edge's fit
// would see the other edge's blur, or too little of the plateau to tell the step from the limb
// rise and the blur (1920x1080, 20 mm = 5.7 px: +-0.3 px per edge). The whole cross-section is
// then one model, the same physics as above without the series expansion:
//
//   I(x) = b0 + b1 u + b2 u^2 + [ a box(e0, e1) + k sqrt((y - e0)(e1 - y)) / r ] (*) G_sigma (*) box_1px
//   u = x - xRef (the background: the floor's glow is a smooth bump around the bar)
//
// r = (e1 - e0) / 2: k is the radiance the limb term adds at the centre line (L0 u for an
// emission law L0 (1 - u + u cos)), a the step at the silhouette. One blur for both edges. The
// limb term is integrated exactly (y = c + r sin(theta), Gauss-Legendre in theta: the integrand
// is smooth), so the model holds for any width; it is used where the bar is too narrow for
// fitEdge's windows (bar_profiles.cpp says when).
struct BarFit {
    bool ok = false;
    double edgePx[2] = {0.0, 0.0};       // e0 < e1, along the profile
    double edgeSigmaPx[2] = {0.0, 0.0};  // their standard uncertainties, as EdgeFit's
    // The correlation of the two edges' errors (positions along the profile): one fit, one
    // blur, levels and width that trade off, so they err together.
    double edgeCorrelation = 0.0;
    double sigmaPx = 0.0;
    double stepLevel = 0.0;   // a
    double limbLevel = 0.0;   // k
    double background = 0.0;  // b0 at xRef (the middle of the starting guesses)
    double rmsResidual = 0.0;
    // How sharply this profile alone fixes the blur: the curvature of its cost in sigma with the
    // edges and levels re-optimised (0 when sigma was held). Weights for a blur shared by many
    // profiles: one thin profile cannot tell a wider bar from more blur, many together can.
    double sigmaInformation = 0.0;
    int samplesUsed = 0;
    int samplesClipped = 0;
};

// Fits both edges of a bar to samples[i] at x0 + i * samplePitchPx. The bar is brighter than the
// background; edge0GuessPx < edge1GuessPx within ~1.5 px of the edges. Uses sigmaGuessPx,
// fitSigma, clipLevel, maxIterations and samplePitchPx of `options` (barWidthPx is the fit's);
// censoredFloors as fitEdge's.
[[nodiscard]] BarFit fitBarProfile(std::span<const float> samples, double x0, double edge0GuessPx,
                                   double edge1GuessPx, const EdgeFitOptions& options,
                                   std::span<const float> censoredFloors = {});

// The thin-bar model's value at pixel centre x (xRef = 0).
[[nodiscard]] double barModelValue(double x, double e0, double e1, double sigmaPx, double b0, double b1,
                                   double a, double k);

}  // namespace hotgauge::measure
