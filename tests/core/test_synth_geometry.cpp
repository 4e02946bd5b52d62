// Synthetic renderer primitives: ray/bar (cylinder, cone, end faces), spheres, limb radiance,
// texture, mixed-pixel test, and the analytic silhouette against a closed form.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/synth/geometry.h"
#include "core/synth/scene.h"

namespace hotgauge::synth {
namespace {

BarState straightBar() {
    BarState b;
    b.present = true;
    b.axisPointMm = {0, 0, 250};
    b.direction = {0, 1, 0};
    b.diameterMm = 190;
    b.headMm = std::numeric_limits<double>::infinity();
    b.tailMm = -std::numeric_limits<double>::infinity();
    return b;
}

TEST(SynthGeometry, RayDownOntoTheAxisHitsTheTopHeadOn) {
    const BarState bar = straightBar();
    const BarHit h = intersectBar({0, 300, 5000}, {0, 0, -1}, bar);
    ASSERT_EQ(h.part, BarPart::Side);
    EXPECT_NEAR(h.t, 5000 - 250 - 95, 1e-9);
    EXPECT_NEAR(h.cosEmission, 1.0, 1e-12);
    EXPECT_NEAR(h.axialMm, 300, 1e-9);
    // A longer direction vector scales t, not the hit.
    const BarHit h2 = intersectBar({0, 300, 5000}, {0, 0, -4}, bar);
    EXPECT_NEAR(h2.t * 4, h.t, 1e-9);
    EXPECT_NEAR(h2.cosEmission, 1.0, 1e-12);
}

TEST(SynthGeometry, GrazingRaysSplitAtTheRadius) {
    const BarState bar = straightBar();
    const BarHit in = intersectBar({95 - 1e-4, 0, 5000}, {0, 0, -1}, bar);
    const BarHit out = intersectBar({95 + 1e-4, 0, 5000}, {0, 0, -1}, bar);
    EXPECT_EQ(in.part, BarPart::Side);
    EXPECT_LT(in.cosEmission, 0.01);
    EXPECT_EQ(out.part, BarPart::None);
    EXPECT_GT(barLineDiscriminant({95 - 1e-4, 0, 5000}, {0, 0, -1}, bar), 0.0);
    EXPECT_LT(barLineDiscriminant({95 + 1e-4, 0, 5000}, {0, 0, -1}, bar), 0.0);
    // Emission cosine at an oblique hit equals the geometric one: x = R sin(a) on top.
    const double a = 0.6;
    const BarHit o = intersectBar({95 * std::sin(a), 0, 5000}, {0, 0, -1}, bar);
    EXPECT_NEAR(o.cosEmission, std::cos(a), 1e-9);
}

TEST(SynthGeometry, ObliqueRayHitsTheCylinderWhereTheAlgebraSays) {
    const BarState bar = straightBar();
    const cv::Vec3d o(-1250, 40, 5000), d(0.26, 0.05, -1.0);
    const BarHit h = intersectBar(o, d, bar);
    ASSERT_EQ(h.part, BarPart::Side);
    const cv::Vec3d p = o + h.t * d;
    EXPECT_NEAR(std::hypot(p[0], p[2] - 250), 95.0, 1e-9);
    EXPECT_NEAR(cv::norm(h.radialMm), 95.0, 1e-9);
}

TEST(SynthGeometry, TaperMakesACone) {
    BarState bar = straightBar();
    bar.taperMmPerM = 4.0;  // +4 mm diameter per metre along +y
    EXPECT_NEAR(bar.diameterAt(1000), 194.0, 1e-12);
    const BarHit h = intersectBar({0, 1000, 5000}, {0, 0, -1}, bar);
    ASSERT_EQ(h.part, BarPart::Side);
    EXPECT_NEAR(h.t, 5000 - 250 - 97, 1e-9);
    EXPECT_EQ(intersectBar({96, 1000, 5000}, {0, 0, -1}, bar).part, BarPart::Side);
    EXPECT_EQ(intersectBar({96, 0, 5000}, {0, 0, -1}, bar).part, BarPart::None);
}

TEST(SynthGeometry, EndFacesCloseAFiniteBar) {
    BarState bar = straightBar();
    bar.headMm = 500;
    bar.tailMm = -2000;
    EXPECT_EQ(intersectBar({0, 600, 5000}, {0, 0, -1}, bar).part, BarPart::None);  // past the head
    const BarHit face = intersectBar({10, 3000, 260}, {0, -1, 0}, bar);            // looking back at the head
    ASSERT_EQ(face.part, BarPart::Head);
    EXPECT_NEAR(face.t, 2500, 1e-9);
    EXPECT_NEAR(face.cosEmission, 1.0, 1e-12);
    const BarHit tail = intersectBar({10, -5000, 260}, {0, 1, 0}, bar);
    ASSERT_EQ(tail.part, BarPart::Tail);
    EXPECT_NEAR(tail.t, 3000, 1e-9);
    bar.present = false;
    EXPECT_EQ(intersectBar({0, 0, 5000}, {0, 0, -1}, bar).part, BarPart::None);
}

TEST(SynthGeometry, SphereEntryAndImpact) {
    const SphereHit h = intersectSphere({0, 0, 0}, {0, 0, 2}, {30, 0, 1000}, 60);
    ASSERT_TRUE(h.hit);
    EXPECT_NEAR(h.impact, 0.5, 1e-12);
    EXPECT_NEAR(h.tEnter * 2, 1000 - std::sqrt(60.0 * 60 - 30 * 30), 1e-9);
    EXPECT_FALSE(intersectSphere({0, 0, 0}, {0, 0, 1}, {61, 0, 1000}, 60).hit);
    EXPECT_FALSE(intersectSphere({0, 0, 0}, {0, 0, -1}, {0, 0, 1000}, 60).hit);  // behind
    EXPECT_NEAR(sphereOpacity(0.7, 0.0), 0.7, 1e-12);
    EXPECT_NEAR(sphereOpacity(0.7, 1.0), 0.0, 1e-12);
}

TEST(SynthGeometry, LimbRadianceFollowsTheLaw) {
    EXPECT_DOUBLE_EQ(limbRadiance(0.8, 0.3, 1.0), 0.8);
    EXPECT_NEAR(limbRadiance(0.8, 0.3, 0.0), 0.8 * 0.7, 1e-15);
    EXPECT_NEAR(limbRadiance(0.8, 0.3, 0.5), 0.8 * (1 - 0.3 * 0.5), 1e-15);
    EXPECT_DOUBLE_EQ(limbRadiance(0.8, 0.0, 0.1), 0.8);
}

TEST(SynthGeometry, TextureIsBoundedSmoothAndSeeded) {
    double lo = 1, hi = -1;
    for (int i = 0; i < 2000; ++i) {
        const double v = scaleTexture(i * 3.7, i * 1.3, 25.0, 5);
        lo = std::min(lo, v);
        hi = std::max(hi, v);
        EXPECT_NEAR(scaleTexture(i * 3.7 + 1e-3, i * 1.3, 25.0, 5), v, 1e-3);
    }
    EXPECT_GE(lo, -1.0);
    EXPECT_LE(hi, 1.0);
    EXPECT_GT(hi - lo, 0.8);
    EXPECT_NE(scaleTexture(12.3, 4.5, 25.0, 5), scaleTexture(12.3, 4.5, 25.0, 6));
    for (double a = -3.1; a < 3.1; a += 0.01) EXPECT_NEAR(fastAtan2(std::sin(a), std::cos(a)), a, 2e-5);
}

TEST(SynthGeometry, MixedPixelsAreThoseWithDifferentCornersOrNearALimb) {
    EXPECT_FALSE(isMixedPixel(1, 1, 1, 1));
    EXPECT_TRUE(isMixedPixel(1, 1, 3, 1));
    EXPECT_TRUE(isMixedPixel(3 | kNearLimbBit, 3 | kNearLimbBit, 3 | kNearLimbBit, 3 | kNearLimbBit));
}

TEST(SynthGeometry, SubsamplesHaveDistinctCoordinatesAndACentredFootprint) {
    for (int n : {4, 25, 64, 100}) {
        std::vector<double> xs, ys;
        double mx = 0, my = 0;
        for (int k = 0; k < n; ++k) {
            const cv::Point2d p = subsamplePosition(k, n);
            EXPECT_GE(p.x, 0.0);
            EXPECT_LT(p.x, 1.0);
            EXPECT_GE(p.y, 0.0);
            EXPECT_LT(p.y, 1.0);
            xs.push_back(p.x);
            ys.push_back(p.y);
            mx += p.x / n;
            my += p.y / n;
        }
        std::sort(xs.begin(), xs.end());
        std::sort(ys.begin(), ys.end());
        EXPECT_EQ(std::unique(xs.begin(), xs.end()), xs.end());
        EXPECT_EQ(std::unique(ys.begin(), ys.end()), ys.end());
        EXPECT_NEAR(mx, 0.5, 1e-12);
        EXPECT_NEAR(my, 0.5, 1e-12);
    }
}

TEST(SynthGeometry, AnalyticSilhouetteMatchesTheClosedFormForAnUndistortedCamera) {
    CameraModel cam;
    cam.intrinsics = Intrinsics{1000, 1000, 675.5, 379.5, 0, 0, 0, 0, 0, {1352, 760}};
    cam.pose = Pose::lookAt({0, 0, 5000}, {0, 0, 250}, {0, 1, 0}, 0.0);
    const BarState bar = straightBar();
    // Tangent planes through the centre, parallel to the axis: x_n = +-R / sqrt(H^2 - R^2).
    const double h = 4750, r = 95;
    const double dx = 1000 * r / std::sqrt(h * h - r * r);
    for (double row : {0.0, 100.0, 379.5, 700.0}) {
        const RowSilhouette s = silhouetteOnRow(cam, bar, row);
        ASSERT_TRUE(s.found);
        EXPECT_NEAR(s.leftPx, 675.5 - dx, 1e-6);
        EXPECT_NEAR(s.rightPx, 675.5 + dx, 1e-6);
    }
}

}  // namespace
}  // namespace hotgauge::synth
