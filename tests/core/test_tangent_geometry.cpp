// True-diameter geometry: tangent planes from rays, and the cylinder tangent to four planes.
#include <gtest/gtest.h>

#include <random>

#include "core/measure/tangent_geometry.h"

namespace hotgauge::measure {
namespace {

struct TangentStation {
    cv::Vec3d left, right;
};

CylinderFit solve(const TangentStation& s, const cv::Vec3d& axisPoint, const cv::Vec3d& dir, double r,
                  double noiseMm, unsigned seed) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> g(0.0, noiseMm);
    std::vector<TangentPlane> planes;
    for (const cv::Vec3d& c : {s.left, s.right}) {
        TangentPlane p[2];
        EXPECT_TRUE(tangentPlanesFrom(c, axisPoint, dir, r, p));
        for (TangentPlane& q : p) {
            q.offsetMm += g(rng);
            planes.push_back(q);
        }
    }
    return fitCylinderToTangentPlanes(planes, {0, 0, 0});
}

TEST(TangentGeometry, RecoversRadiusAndAxisExactlyForTheAcrossBaseline) {
    const TangentStation s{{-1250, 0, 5000}, {1250, 0, 5000}};
    const cv::Vec3d axisPoint(37.0, 0.0, 250.0), dir = cv::normalize(cv::Vec3d(0.05, 1.0, 0.0));
    const CylinderFit f = solve(s, axisPoint, dir, 95.0, 0.0, 1);
    ASSERT_TRUE(f.ok);
    EXPECT_NEAR(f.radiusMm, 95.0, 1e-9);
    EXPECT_NEAR(std::abs(f.axisDirection.dot(dir)), 1.0, 1e-12);
    // The returned point lies on the true axis.
    cv::Vec3d d = f.axisPoint - axisPoint;
    d -= d.dot(dir) * dir;
    EXPECT_LT(cv::norm(d), 1e-8);
    EXPECT_LT(f.residualMm, 1e-9);
}

TEST(TangentGeometry, PlanarWidthIsInflatedByTheViewingAngleButTheFitIsNot) {
    // A single camera 14 degrees off vertical: the tangent planes cross the horizontal plane
    // through the axis about D / cos(theta) apart (docs/physics.md, "Viewing angle").
    const cv::Vec3d cam(-1250, 0, 5000), axisPoint(0, 0, 250), dir(0, 1, 0);
    TangentPlane p[2];
    ASSERT_TRUE(tangentPlanesFrom(cam, axisPoint, dir, 95.0, p));
    double xs[2];
    for (int k = 0; k < 2; ++k) xs[k] = (p[k].offsetMm - p[k].normal[2] * 250.0) / p[k].normal[0];
    const double planar = std::abs(xs[1] - xs[0]);
    const double theta = std::atan2(1250.0, 4750.0);
    EXPECT_NEAR(planar, 190.0 / std::cos(theta), 0.05 * 190.0 * (1.0 / std::cos(theta) - 1.0));
    EXPECT_GT(planar - 190.0, 5.0);
}

TEST(TangentGeometry, NoiseGivesProportionateErrors) {
    const TangentStation s{{-1250, 0, 5000}, {1250, 300, 4600}};
    double sum = 0, sum2 = 0;
    const int n = 200;
    for (int i = 0; i < n; ++i) {
        const CylinderFit f = solve(s, {0, 0, 300}, {0, 1, 0}, 95.0, 0.1, 100 + i);
        ASSERT_TRUE(f.ok);
        sum += f.radiusMm - 95.0;
        sum2 += (f.radiusMm - 95.0) * (f.radiusMm - 95.0);
    }
    const double rms = std::sqrt(sum2 / n);
    // Four equations, three unknowns, 0.1 mm per plane: the radius error is of that order.
    EXPECT_LT(std::abs(sum / n), 0.02);
    EXPECT_LT(rms, 0.2);
    EXPECT_GT(rms, 0.02);
}

TEST(TangentGeometry, BaselineAlongTheBarIsFlaggedAsIllConditioned) {
    const TangentStation across{{-1250, 0, 5000}, {1250, 0, 5000}};
    const TangentStation along{{0, -1250, 5000}, {0, 1250, 5000}};
    const CylinderFit good = solve(across, {0, 0, 250}, {0, 1, 0}, 95.0, 0.0, 1);
    const CylinderFit bad = solve(along, {0, 0, 250}, {0, 1, 0}, 95.0, 0.0, 1);
    ASSERT_TRUE(good.ok);
    // Along the bar both centres project to one point of the cross-section: size and distance
    // trade off, and the sensitivities say so (docs/physics.md, "Baseline along the bar").
    EXPECT_LT(good.radiusSensitivity, 3.0);
    EXPECT_TRUE(!bad.ok || bad.radiusSensitivity > 100.0 * good.radiusSensitivity);
}

TEST(TangentGeometry, PlaneFitFromRaysRecoversTheTangentPlane) {
    const cv::Vec3d cam(-1250, 40, 5000), axisPoint(10, 0, 250), dir = cv::normalize(cv::Vec3d(0.2, 1, 0));
    TangentPlane truth[2];
    ASSERT_TRUE(tangentPlanesFrom(cam, axisPoint, dir, 60.0, truth));
    // Rays from the camera to points along the tangent line on the cylinder.
    const cv::Vec3d radial = -truth[0].normal;
    std::vector<cv::Vec3d> rays;
    for (double s = -800; s <= 800; s += 50) rays.push_back(axisPoint + 60.0 * radial + s * dir - cam);
    const TangentPlane p = fitTangentPlane(cam, rays, axisPoint - cam);
    EXPECT_NEAR(p.normal.dot(truth[0].normal), 1.0, 1e-12);
    EXPECT_NEAR(p.offsetMm, truth[0].offsetMm, 1e-6);
    EXPECT_LT(p.rmsRadians, 1e-7);  // sqrt of an eigenvalue at rounding level
}

}  // namespace
}  // namespace hotgauge::measure
