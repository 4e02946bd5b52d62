// The renderer's silhouettes are where the geometry says: in a noise-free render (no texture, no
// limb darkening, flat floor, blur on) each row's edge positions match the
// analytic tangent-plane silhouette (exact camera model, distortion included). Each edge is
// located by fitting the known blurred-ramp profile to the row's samples around it.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "core/measure/bar_profiles.h"
#include "core/synth/renderer.h"
#include "core/synth/scene.h"
#include "tests/support/synth_scenes.h"

namespace hotgauge::synth {
namespace {

// Half-size station: same field of view as the demo's 2704 x 1520 at focal 2000.
SceneSpec cleanScene() {
    SceneSpec s;
    synth::resizeCameras(s, 1352, 760);
    s.bar.limbDarkening = 0;
    testsupport::keepOnlyTheBar(s);
    s.sensor.blurSigmaPx = 1.0;
    s.sensor.gamma = 1.0;
    return s;
}

// The exact row profile of a straight edge through the pipeline. The edge crosses row j at e
// and moves by t pixels per row (x = e + t (y - j)); the bar lies at larger x. A pixel centred
// at (X, Y) is covered by the bar over cover(X - e - t (Y - j), t) of its area; the blur's own
// discrete kernel (the one cv::GaussianBlur uses for this sigma) then mixes neighbours.
class EdgeProfile {
  public:
    explicit EdgeProfile(double sigma) {
        const int ksize = (static_cast<int>(std::lround(sigma * 8 + 1))) | 1;
        cv::Mat k = cv::getGaussianKernel(ksize, sigma, CV_64F);
        kernel_.assign(k.begin<double>(), k.end<double>());
        half_ = ksize / 2;
    }
    // Bar fraction seen by the sample at x = e + u on the edge's row.
    [[nodiscard]] double operator()(double u, double t) const {
        double sum = 0;
        for (int l = -half_; l <= half_; ++l) {
            double rowSum = 0;
            for (int k = -half_; k <= half_; ++k) rowSum += kernel_[k + half_] * cover(u - k + t * l, t);
            sum += kernel_[l + half_] * rowSum;
        }
        return sum;
    }

  private:
    // Integral over the pixel's height of the ramp clamp(w - t eta + 1/2, 0, 1).
    static double ramp(double z) { return std::clamp(z + 0.5, 0.0, 1.0); }
    static double rampIntegral(double z) {
        return z < -0.5 ? 0.0 : z > 0.5 ? z : 0.5 * (z + 0.5) * (z + 0.5);
    }
    static double cover(double w, double t) {
        if (std::abs(t) < 1e-9) return ramp(w);
        return (rampIntegral(w + 0.5 * std::abs(t)) - rampIntegral(w - 0.5 * std::abs(t))) / std::abs(t);
    }
    std::vector<double> kernel_;
    int half_ = 0;
};

// Edge position fitted to the row's samples around x0 (least squares, golden section).
double fitEdge(const double* v, double x0, double slope, bool rising, double lo, double hi,
               const EdgeProfile& F) {
    const int c = static_cast<int>(std::floor(x0));
    auto sse = [&](double e) {
        double s = 0;
        for (int i = c - 3; i <= c + 4; ++i) {
            const double f = F(i - e, slope);
            const double r = v[i] - (lo + (hi - lo) * (rising ? f : 1.0 - f));
            s += r * r;
        }
        return s;
    };
    const double g = 0.5 * (std::sqrt(5.0) - 1);
    double a = x0 - 0.7, b = x0 + 0.7;
    double m1 = b - g * (b - a), m2 = a + g * (b - a);
    double f1 = sse(m1), f2 = sse(m2);
    for (int it = 0; it < 45; ++it) {
        if (f1 < f2) {
            b = m2;
            m2 = m1;
            f2 = f1;
            m1 = b - g * (b - a);
            f1 = sse(m1);
        } else {
            a = m1;
            m1 = m2;
            f1 = f2;
            m2 = a + g * (b - a);
            f2 = sse(m2);
        }
    }
    return 0.5 * (a + b);
}

struct EdgeStats {
    int edges = 0;
    double meanAbs = 0, maxAbs = 0, meanSigned = 0;
};

EdgeStats compareEdges(const SceneSpec& spec, Side side, double timeS) {
    Renderer r(spec);
    const Exposure ex = recordingExposure(spec, timeS);
    const cv::Mat img = r.image(side, ex, 1);
    cv::Mat v;
    img.convertTo(v, CV_64F, 1.0 / 65535.0);
    const double floorLevel = spec.floor.radiance * spec.sensor.exposureGain;
    const double barLevel = spec.bar.radiance * spec.sensor.exposureGain;
    const EdgeProfile profile(spec.sensor.blurSigmaPx);
    const CameraModel& cam = r.camera(side);
    EdgeStats st;
    for (int y = 8; y < v.rows - 8; ++y) {
        const RowSilhouette truth = silhouetteOnRow(cam, ex.bar, y);
        const RowSilhouette above = silhouetteOnRow(cam, ex.bar, y - 1);
        const RowSilhouette below = silhouetteOnRow(cam, ex.bar, y + 1);
        if (!truth.found || !above.found || !below.found || truth.leftPx < 8 || truth.rightPx > v.cols - 9)
            continue;
        const double* row = v.ptr<double>(y);
        for (int e = 0; e < 2; ++e) {
            const double expected = e == 0 ? truth.leftPx : truth.rightPx;
            const double slope =
                e == 0 ? 0.5 * (below.leftPx - above.leftPx) : 0.5 * (below.rightPx - above.rightPx);
            const double measured = fitEdge(row, expected, slope, e == 0, floorLevel, barLevel, profile);
            const double err = measured - expected;
            st.meanAbs += std::abs(err);
            st.meanSigned += err;
            st.maxAbs = std::max(st.maxAbs, std::abs(err));
            ++st.edges;
        }
    }
    if (st.edges > 0) {
        st.meanAbs /= st.edges;
        st.meanSigned /= st.edges;
    }
    std::printf("[ synth edges ] %s: %d edges, mean |err| %.4f px, mean err %+.4f px, max |err| %.4f px\n",
                sideName(side), st.edges, st.meanAbs, st.meanSigned, st.maxAbs);
    return st;
}

TEST(SynthEdges, StraightBarBothCamerasMatchAnalyticSilhouette) {
    const SceneSpec spec = cleanScene();
    for (Side side : {Side::Left, Side::Right}) {
        const EdgeStats st = compareEdges(spec, side, 0.0);
        EXPECT_GT(st.edges, 1000);
        EXPECT_LT(st.meanAbs, 0.02);
        EXPECT_LT(st.maxAbs, 0.03);
    }
}

TEST(SynthEdges, BarAtAnAngleUnequalHeightsAndRollMatchAnalyticSilhouette) {
    SceneSpec spec = cleanScene();
    spec.bar.yawDeg = 25.0;
    spec.bar.axisXMm = 120.0;
    spec.right.positionZMm = 5400.0;
    spec.right.positionYMm = 600.0;
    spec.right.rollDeg = 3.0;
    spec.left.k1 = -0.09;
    for (Side side : {Side::Left, Side::Right}) {
        const EdgeStats st = compareEdges(spec, side, 0.0);
        EXPECT_GT(st.edges, 1000);
        EXPECT_LT(st.meanAbs, 0.02);
        EXPECT_LT(st.maxAbs, 0.03);
    }
}

// ---- The engine's own edge locator on thin rendered bars -----------------------------------------
// observeBar's edges against the analytic silhouette, on a bar only ~5.7 px wide (20 mm at
// 1920x1080, focal 1420): the full radiometry (limb darkening, scale texture, floor glow, blur)
// and the sensor's noise and quantisation. Errors along the profile's normal, positive outwards.
struct ThinEdgeStats {
    int profiles = 0;
    double meanOut[2] = {0, 0};
    double rms = 0, widthPx = 0;
};

ThinEdgeStats thinBarEdges(const SceneSpec& spec, const measure::ProfileOptions& po) {
    Renderer r(spec);
    const Exposure ex = recordingExposure(spec, 0.0);
    const cv::Mat img = r.image(Side::Left, ex, 7);
    cv::Mat lin;
    measure::toLinearFloat(img, 1.0, lin);
    const measure::BarObservation obs = measure::observeBar(lin, po);
    const CameraModel& cam = r.camera(Side::Left);
    ThinEdgeStats st;
    EXPECT_TRUE(obs.found) << obs.why;
    for (const measure::BarProfile& p : obs.profiles) {
        if (!p.ok) continue;
        double e[2];
        bool have = true;
        for (int s = 0; s < 2 && have; ++s) {
            const cv::Point2d q = p.edge[s].px;
            const RowSilhouette truth = silhouetteOnRow(cam, ex.bar, q.y);
            have = truth.found;
            if (!have) break;
            const double xt =
                std::abs(q.x - truth.leftPx) < std::abs(q.x - truth.rightPx) ? truth.leftPx : truth.rightPx;
            // A point displaced by dx along the row is dx n_x off the edge along the normal;
            // edge[0] lies on the negative side of the normal, edge[1] on the positive side.
            e[s] = (q.x - xt) * obs.normalDir[0] * (s == 0 ? -1.0 : 1.0);
        }
        if (!have) continue;
        for (int s = 0; s < 2; ++s) st.meanOut[s] += e[s], st.rms += e[s] * e[s];
        st.widthPx += cv::norm(p.edge[1].px - p.edge[0].px);
        ++st.profiles;
    }
    if (st.profiles) {
        for (double& m : st.meanOut) m /= st.profiles;
        st.rms = std::sqrt(st.rms / (2 * st.profiles));
        st.widthPx /= st.profiles;
    }
    return st;
}

TEST(SynthEdges, ThinBarEdgesUnbiasedWithTheWholeProfileModel) {
    SceneSpec spec;
    for (SynthCameraSpec* c : {&spec.left, &spec.right})
        c->widthPx = 1920, c->heightPx = 1080, c->focalPx = 1420;
    spec.bar.diameterMm = 20;
    measure::ProfileOptions known, shared,
        separate;  // known: the lens blur as configured (1 px, the scene's)
    shared.thinBarFitsBlur = true;
    separate.minSeparateInsidePx = 0.0;  // the two separate edge windows of a wide bar
    auto report = [](const char* what, const ThinEdgeStats& st) {
        std::printf(
            "[ thin bar ] %-44s %.2f px wide, %d profiles: mean %+.4f / %+.4f px outwards, rms %.4f px\n",
            what, st.widthPx, st.profiles, st.meanOut[0], st.meanOut[1], st.rms);
    };
    SceneSpec clean = spec;
    clean.sensor.fullWellElectrons = 0, clean.sensor.readNoiseFraction = 0, clean.sensor.bitDepth = 16;
    SceneSpec flat = clean;  // no limb darkening, texture or glow: the renderer's plain blurred box
    flat.bar.limbDarkening = 0, flat.bar.scaleContrast = 0, flat.floor.glow = 0;
    const ThinEdgeStats k = thinBarEdges(spec, known), s = thinBarEdges(spec, shared),
                        sep = thinBarEdges(spec, separate);
    const ThinEdgeStats kc = thinBarEdges(clean, known), sc = thinBarEdges(clean, shared),
                        kf = thinBarEdges(flat, known);
    report("8-bit, noise, lens blur (default)", k);
    report("8-bit, noise, blur the profiles agree on", s);
    report("8-bit, noise, separate edge fits (before)", sep);
    report("16-bit, no noise, lens blur", kc);
    report("16-bit, no noise, blur the profiles agree on", sc);
    report("16-bit, no noise, flat bar, lens blur", kf);
    for (const ThinEdgeStats* st : {&k, &kc, &kf}) {
        EXPECT_GT(st->profiles, 60);
        // Measured under 0.01 px per edge. It was -0.05 px (inwards) with the limb darkening on
        // until the renderer blurred the radiance before the pixel integrates it, as the model
        // does (test_synth_limb_pixels.cpp); the 8-bit noise adds ~0.008 px of standard error.
        EXPECT_LT(std::abs(st->meanOut[0]), 0.03);
        EXPECT_LT(std::abs(st->meanOut[1]), 0.03);
        EXPECT_LT(st->rms, 0.1);
    }
    EXPECT_LT(std::abs(kf.meanOut[0]) + std::abs(kf.meanOut[1]), 0.02);
    // The blur a thin bar gives itself: noise-free within 0.02 px (0.13 px outwards against the
    // old render), but 8-bit noise biases the shared blur (edges -0.07 px): held at that level;
    // the lens blur as configured stays the default.
    EXPECT_LT(std::max(std::abs(s.meanOut[0]), std::abs(s.meanOut[1])), 0.1);
    EXPECT_LT(std::max(std::abs(sc.meanOut[0]), std::abs(sc.meanOut[1])), 0.03);
    // Separate windows on a 5.7 px bar: biased outwards and far noisier.
    EXPECT_GT(std::max(std::abs(sep.meanOut[0]), std::abs(sep.meanOut[1])), 0.05);
}

}  // namespace
}  // namespace hotgauge::synth
