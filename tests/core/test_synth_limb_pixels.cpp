// Which side of the thin-bar edge bias is wrong, the renderer or the whole-profile fit: both are
// checked against an exact render made independently of the renderer's pixel assembly. Every
// pixel of the exact render is the mean of the traced radiance over a dense lattice of exact
// camera rays through the pixel's own footprint (thousands per pixel, no corner table, no
// heuristics about which pixels need it); the optics blur is then applied to both alike.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "core/measure/edge_model.h"
#include "core/synth/renderer.h"
#include "core/synth/scene.h"
#include "tests/support/synth_scenes.h"

namespace hotgauge::synth {
namespace {

// 20 mm at 1920 x 1080, focal 1420: a bar ~5.7 px wide. Only the bar's own radiometry: no
// texture, glow, rollers, steam or noise, so any difference is the limb darkening's pixels.
SceneSpec thinLimbScene(double limbDarkening, double axisXMm) {
    SceneSpec s;
    for (SynthCameraSpec* c : {&s.left, &s.right}) c->widthPx = 1920, c->heightPx = 1080, c->focalPx = 1420;
    s.bar.diameterMm = 20;
    s.bar.limbDarkening = limbDarkening;
    s.bar.axisXMm = axisXMm;  // the silhouette's sub-pixel phase (0.26 px per mm here)
    testsupport::keepOnlyTheBar(s);
    return s;
}

// Pixel (x, y) covers [x - 1/2, x + 1/2] x [y - 1/2, y + 1/2]. A Fibonacci lattice of 6765 points
// (F20, generator F19): every point has its own x and its own y, so an edge in any direction sees
// 6765 coverage levels, and a sqrt-like limb is integrated to ~1e-5.
double exactPixel(const SceneSpec& spec, const Exposure& ex, const CameraModel& cam, int x, int y) {
    constexpr int kN = 6765, kG = 4181;
    const cv::Matx33d camToWorld = cam.pose.R.t();
    const cv::Vec3d eye = cam.centreWorld();
    double sum = 0;
    for (int i = 0; i < kN; ++i) {
        const double fx = (i + 0.5) / kN;
        const double gy = (static_cast<double>(i) * kG + 0.5) / kN;
        const double fy = gy - std::floor(gy);
        const cv::Point2d n = cam.pixelToNormalised({x - 0.5 + fx, y - 0.5 + fy});
        sum += traceRay(spec, ex, eye, camToWorld * cv::Vec3d(n.x, n.y, 1.0)).radiance;
    }
    return sum / kN;
}

// The optics as physics has them: the PSF blurs the continuous radiance field, the pixel then
// integrates the blurred field. Radiance on a grid of 1/16-px cells (each the mean of a 13-point
// lattice of exact rays), a Gaussian sampled at 1/16 px (continuous to ~1e-12 at that pitch),
// then the mean over each pixel's 16 x 16 cells. `roi` in pixels; the grid reaches 5 sigma beyond.
cv::Mat physicalImage(const SceneSpec& spec, const Exposure& ex, const CameraModel& cam,
                      const cv::Rect& roi) {
    constexpr int kSub = 16, kL = 13, kLg = 8;
    const double sigma = spec.sensor.blurSigmaPx;
    const int halo = static_cast<int>(std::ceil(5 * sigma));
    const int fx0 = (roi.x - halo) * kSub, fy0 = (roi.y - halo) * kSub;
    const int fw = (roi.width + 2 * halo) * kSub, fh = (roi.height + 2 * halo) * kSub;
    const cv::Matx33d camToWorld = cam.pose.R.t();
    const cv::Vec3d eye = cam.centreWorld();
    cv::Mat fine(fh, fw, CV_64F);
    for (int j = 0; j < fh; ++j)
        for (int i = 0; i < fw; ++i) {
            double sum = 0;
            for (int k = 0; k < kL; ++k) {
                const double gy = (static_cast<double>(k) * kLg + 0.5) / kL;
                // Cell (i, j) covers pixel coordinates [(fx0 + i) / kSub - 1/2, + 1/kSub).
                const double x = (fx0 + i + (k + 0.5) / kL) / kSub - 0.5;
                const double y = (fy0 + j + (gy - std::floor(gy))) / kSub - 0.5;
                const cv::Point2d n = cam.pixelToNormalised({x, y});
                sum += traceRay(spec, ex, eye, camToWorld * cv::Vec3d(n.x, n.y, 1.0)).radiance;
            }
            fine.at<double>(j, i) = sum / kL;
        }
    const int kr = halo * kSub;
    cv::Mat kernel(2 * kr + 1, 1, CV_64F);
    double ks = 0;
    for (int t = -kr; t <= kr; ++t)
        ks += kernel.at<double>(t + kr) = std::exp(-0.5 * std::pow(t / (sigma * kSub), 2));
    kernel /= ks;
    cv::Mat blurred;
    cv::sepFilter2D(fine, blurred, CV_64F, kernel, kernel, cv::Point(-1, -1), 0, cv::BORDER_REPLICATE);
    cv::Mat out(roi.size(), CV_32F);
    for (int y = 0; y < roi.height; ++y)
        for (int x = 0; x < roi.width; ++x)
            out.at<float>(y, x) = static_cast<float>(
                cv::mean(blurred(cv::Rect((x + halo) * kSub, (y + halo) * kSub, kSub, kSub)))[0]);
    return out;
}

struct LimbComparison {
    double maxPixelDiff = 0;              // renderer - exact pixel means (radiance(), before the optics)
    double physicalOut[2] = {0, 0};       // fitted edge - silhouette on physicalImage, mean, + = outwards
    double renderOut[2] = {0, 0};         // the same on the renderer's image() (16 bit, no noise)
    double pixelThenBlurOut[2] = {0, 0};  // exact pixel means blurred by a sampled Gaussian
    int rows = 0;
};

// Rows around the measuring section, where the bar crosses the image almost vertically: each
// row is a profile across it (pitch 1 px), fitted whole with the lens blur known.
LimbComparison compareLimbPixels(const SceneSpec& spec) {
    Renderer r(spec);
    const Exposure ex = recordingExposure(spec, 0.0);
    const CameraModel& cam = r.camera(Side::Left);
    const cv::Mat radiance = r.radiance(Side::Left, ex);
    cv::Mat rendered;
    r.image(Side::Left, ex, 1).convertTo(rendered, CV_32F, 1.0 / 65535.0);
    const cv::Point2d c = cam.project(ex.bar.pointAt(stationAxialMm(spec, ex.bar)));
    constexpr int kRows = 8, kMargin = 5, kHalfCols = 11;  // 5 rows of margin for the 9-tap blur
    const int y0 = static_cast<int>(std::lround(c.y)) - kRows / 2 - kMargin;
    const int x0 = static_cast<int>(std::lround(c.x)) - kHalfCols;
    const cv::Rect roi(x0, y0, 2 * kHalfCols + 1, kRows + 2 * kMargin);
    cv::Mat exact(roi.size(), CV_32F);
    LimbComparison out;
    for (int j = 0; j < roi.height; ++j)
        for (int i = 0; i < roi.width; ++i) {
            exact.at<float>(j, i) = static_cast<float>(exactPixel(spec, ex, cam, x0 + i, y0 + j));
            out.maxPixelDiff = std::max(
                out.maxPixelDiff,
                std::abs(static_cast<double>(radiance.at<float>(y0 + j, x0 + i)) - exact.at<float>(j, i)));
        }
    // The pixel means blurred as if each pixel's light sat at its centre (the bar is uniform
    // along its length: the replicated border rows are what the true neighbours would be).
    cv::Mat pixelThenBlur;
    cv::GaussianBlur(exact, pixelThenBlur, cv::Size(0, 0), spec.sensor.blurSigmaPx, spec.sensor.blurSigmaPx,
                     cv::BORDER_REPLICATE);
    const cv::Mat physical = physicalImage(spec, ex, cam, roi);
    const cv::Mat renderedRoi = rendered(roi);
    measure::EdgeFitOptions fo;
    fo.sigmaGuessPx = spec.sensor.blurSigmaPx;
    fo.fitSigma = false;
    for (int j = kMargin; j < kMargin + kRows; ++j) {
        const RowSilhouette truth = silhouetteOnRow(cam, ex.bar, y0 + j);
        EXPECT_TRUE(truth.found);
        if (!truth.found) continue;
        const cv::Mat* imgs[3] = {&physical, &renderedRoi, &pixelThenBlur};
        double* outs[3] = {out.physicalOut, out.renderOut, out.pixelThenBlurOut};
        for (int k = 0; k < 3; ++k) {
            const float* row = imgs[k]->ptr<float>(j);
            const std::vector<float> samples(row, row + roi.width);
            const measure::BarFit f =
                measure::fitBarProfile(samples, x0, truth.leftPx + 0.3, truth.rightPx - 0.3, fo);
            EXPECT_TRUE(f.ok);
            outs[k][0] += truth.leftPx - f.edgePx[0];
            outs[k][1] += f.edgePx[1] - truth.rightPx;
        }
        ++out.rows;
    }
    for (double* o : {out.physicalOut, out.renderOut, out.pixelThenBlurOut})
        for (int s = 0; s < 2; ++s) o[s] /= std::max(1, out.rows);
    std::printf(
        "[ limb pixels ] u %.1f: max |radiance - exact pixel| %.5f; edges outwards: physical %+.4f / %+.4f "
        "px, "
        "renderer %+.4f / %+.4f px, pixel means then blur %+.4f / %+.4f px (%d rows)\n",
        spec.bar.limbDarkening, out.maxPixelDiff, out.physicalOut[0], out.physicalOut[1], out.renderOut[0],
        out.renderOut[1], out.pixelThenBlurOut[0], out.pixelThenBlurOut[1], out.rows);
    return out;
}

// The whole-profile fit is right: on the physically exact image its edges are on the silhouette
// (to 0.002 px). The renderer was wrong: it blurred its pixel means as if each pixel's light sat
// at its centre, which on a 5.7-px limb-darkened bar moves the fitted edges by -0.06 to +0.09 px
// with the silhouette's sub-pixel phase (-0.06 / -0.04 px at phase 0, u 0.3 / 0.6: the bench's
// -0.05 px), and it took the pixels inside the limb from their corners (up to 0.025 too dark at
// u 0.6). The same wrong order applied to the exact pixel means is checked too, so that the test
// is seen to tell the two apart.
TEST(SynthLimbPixels, ThinLimbDarkenedBarRendersAsThePhysicalImage) {
    const struct { double u, axisXMm; } cases[] = {{0.3, 0.0}, {0.6, 0.0}, {0.3, 1.8}};
    for (const auto& cs : cases) {
        const LimbComparison c = compareLimbPixels(thinLimbScene(cs.u, cs.axisXMm));
        const std::string what =
            "u " + std::to_string(cs.u) + ", axis x " + std::to_string(cs.axisXMm) + " mm";
        ASSERT_EQ(c.rows, 8);
        for (int s = 0; s < 2; ++s) {
            EXPECT_LT(std::abs(c.physicalOut[s]), 0.005)
                << "the whole-profile fit on the physical image, " << what;
            // Measured 0.002-0.012 px over four phases: the half-pixel grid's own quadrature.
            EXPECT_LT(std::abs(c.renderOut[s] - c.physicalOut[s]), 0.015) << "the renderer's image, " << what;
            EXPECT_GT(std::abs(c.pixelThenBlurOut[s] - c.physicalOut[s]), 0.03)
                << "the blur's order matters, " << what;
        }
        // A silhouette pixel has 64 samples: an edge along the pixel grid sees 64 coverage levels,
        // +-0.5/64 of the 0.76 step at worst (measured 0.0025).
        EXPECT_LT(c.maxPixelDiff, 0.006) << what;
    }
}

}  // namespace
}  // namespace hotgauge::synth
