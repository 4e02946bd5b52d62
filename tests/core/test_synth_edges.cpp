// The renderer's silhouettes are where the geometry says: in a noise-free render (no texture, no
// limb darkening, flat floor, blur on) each row's edge positions match the
// analytic tangent-plane silhouette (exact camera model, distortion included). Each edge is
// located by fitting the known blurred-ramp profile to the row's samples around it.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "core/synth/renderer.h"
#include "core/synth/scene.h"

namespace hotgauge::synth {
namespace {

// Half-size station: same field of view as the demo's 2704 x 1520 at focal 2000.
SceneSpec cleanScene() {
    SceneSpec s;
    synth::resizeCameras(s, 1352, 760);
    s.bar.limbDarkening = 0;
    s.bar.scaleContrast = 0;
    s.floor.glow = 0;
    s.floor.rollerWidthMm = 0;
    s.steam.blobsPerFrame = 0;
    s.sensor.fullWellElectrons = 0;
    s.sensor.readNoiseFraction = 0;
    s.sensor.bitDepth = 16;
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
double fitEdge(const double* v, double x0, double slope, bool rising, double lo, double hi, const EdgeProfile& F) {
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
        if (!truth.found || !above.found || !below.found || truth.leftPx < 8 || truth.rightPx > v.cols - 9) continue;
        const double* row = v.ptr<double>(y);
        for (int e = 0; e < 2; ++e) {
            const double expected = e == 0 ? truth.leftPx : truth.rightPx;
            const double slope = e == 0 ? 0.5 * (below.leftPx - above.leftPx) : 0.5 * (below.rightPx - above.rightPx);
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

}  // namespace
}  // namespace hotgauge::synth
