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

// Rays along one tangent line of the cylinder, each turned across its plane by a random angle of
// standard deviation sigmaRad: what the edge fits give the engine.
std::vector<cv::Vec3d> noisyRays(const cv::Vec3d& cam, const TangentPlane& truth, const cv::Vec3d& axisPoint,
                                 const cv::Vec3d& dir, double r, double sigmaRad, std::mt19937& rng) {
    std::normal_distribution<double> g(0.0, sigmaRad);
    std::vector<cv::Vec3d> rays;
    for (double s = -400; s <= 400; s += 30) {
        const cv::Vec3d d = cv::normalize(axisPoint - r * truth.normal + s * dir - cam);
        rays.push_back(cv::normalize(d + g(rng) * truth.normal));
    }
    return rays;
}

struct SigmaCheck {
    double rmsRadius = 0, rmsHeight = 0;      // observed over the trials
    double sigmaRadius = 0, sigmaHeight = 0;  // reported (root mean square)
};

// Trials of a station whose rays have angular noise: the radius and height errors against
// cylinderSigma's figures.
SigmaCheck checkSigma(const TangentStation& s, const cv::Vec3d& axisPoint, const cv::Vec3d& dir, double r,
                      double sigmaRad, int trials) {
    std::mt19937 rng(7);
    const cv::Vec3d section = axisPoint;
    SigmaCheck c;
    for (int t = 0; t < trials; ++t) {
        std::vector<TangentPlane> planes;
        for (const cv::Vec3d& cam : {s.left, s.right}) {
            TangentPlane truth[2];
            EXPECT_TRUE(tangentPlanesFrom(cam, axisPoint, dir, r, truth));
            for (const TangentPlane& q : truth) {
                const std::vector<cv::Vec3d> rays = noisyRays(cam, q, axisPoint, dir, r, sigmaRad, rng);
                const std::vector<double> variances(rays.size(), sigmaRad * sigmaRad);
                planes.push_back(fitTangentPlane(cam, rays, axisPoint - cam, variances));
            }
        }
        const CylinderFit f = fitCylinderToTangentPlanes(planes, section);
        const CylinderSigma sg = cylinderSigma(planes, section, section);
        EXPECT_TRUE(f.ok);
        c.rmsRadius += (f.radiusMm - r) * (f.radiusMm - r);
        c.rmsHeight += (axisHeightAt(f, section) - axisPoint[2]) * (axisHeightAt(f, section) - axisPoint[2]);
        c.sigmaRadius += sg.radiusMm * sg.radiusMm;
        c.sigmaHeight += sg.heightMm * sg.heightMm;
    }
    for (double* v : {&c.rmsRadius, &c.rmsHeight, &c.sigmaRadius, &c.sigmaHeight})
        *v = std::sqrt(*v / trials);
    return c;
}

TEST(TangentGeometry, ReportedSigmaMatchesTheScatterOfTheFit) {
    // Across the bar and 5 degrees from it, 20 urad per ray
    // (~0.06 px at f 3000): 400 trials fix an RMS to +-4 %, so within 12 %.
    const cv::Vec3d axisPoint(20, 0, 250), dir(0, 1, 0);
    const double a = 5.0 * CV_PI / 180.0;
    const TangentStation stations[2] = {
        {{-1250, 0, 5000}, {1250, 0, 5000}},
        {{-1250 * std::sin(a), -1250 * std::cos(a), 5000}, {1250 * std::sin(a), 1250 * std::cos(a), 5000}}};
    double across = 0;
    for (const TangentStation& s : stations) {
        const SigmaCheck c = checkSigma(s, axisPoint, dir, 95.0, 20e-6, 400);
        EXPECT_NEAR(c.sigmaRadius / c.rmsRadius, 1.0, 0.12);
        EXPECT_NEAR(c.sigmaHeight / c.rmsHeight, 1.0, 0.12);
        if (across == 0)
            across = c.sigmaHeight;
        else
            EXPECT_GT(c.sigmaHeight, 3.0 * across)
                << "the baseline near the bar's direction fixes the height worse (the radius much less: D / "
                   "L moves by D / L per mm of height)";
    }
}

TEST(TangentGeometry, PlaneTiltCovarianceFollowsTheRaysVariances) {
    // The plane's scatter-based covariance (no variances given) and the one from the variances
    // agree when the rays' noise is what the variances say.
    const cv::Vec3d cam(-1250, 0, 5000), axisPoint(0, 0, 250), dir(0, 1, 0);
    TangentPlane truth[2];
    ASSERT_TRUE(tangentPlanesFrom(cam, axisPoint, dir, 95.0, truth));
    std::mt19937 rng(3);
    double given = 0, scatter = 0, observed = 0;
    const int trials = 300;
    for (int t = 0; t < trials; ++t) {
        const std::vector<cv::Vec3d> rays = noisyRays(cam, truth[0], axisPoint, dir, 95.0, 30e-6, rng);
        const TangentPlane a =
            fitTangentPlane(cam, rays, axisPoint - cam, std::vector<double>(rays.size(), 9e-10));
        const TangentPlane b = fitTangentPlane(cam, rays, axisPoint - cam);
        given += a.tiltCovariance(0, 0), scatter += b.tiltCovariance(0, 0);
        const double tilt = (a.normal - truth[0].normal).dot(a.tilt[0]);
        observed += tilt * tilt;
    }
    EXPECT_NEAR(std::sqrt(given / observed), 1.0, 0.12);
    EXPECT_NEAR(std::sqrt(scatter / observed), 1.0, 0.12);
}

TEST(TangentGeometry, CameraPoseSigmaMatchesMovedCameras) {
    // Planes as a miscalibrated camera gives them: each camera turned about its centre and shifted
    // at random (1e-5 rad, 0.5 mm per axis, independent), against cameraPoseSigma for that
    // covariance.
    const TangentStation s{{-1250, 100, 5000}, {1250, -100, 4800}};
    const cv::Vec3d axisPoint(0, 0, 250), dir = cv::normalize(cv::Vec3d(0.1, 1, 0)), section = axisPoint;
    cv::Matx<double, 12, 12> cov = cv::Matx<double, 12, 12>::zeros();
    for (int p = 0; p < 12; ++p) cov(p, p) = (p % 6) < 3 ? 1e-10 : 0.25;
    std::vector<TangentPlane> truth;
    for (const cv::Vec3d& cam : {s.left, s.right}) {
        TangentPlane q[2];
        ASSERT_TRUE(tangentPlanesFrom(cam, axisPoint, dir, 95.0, q));
        truth.push_back(q[0]), truth.push_back(q[1]);
    }
    const int cameraOf[4] = {0, 0, 1, 1};
    const CylinderSigma reported = cameraPoseSigma(truth, cameraOf, cov, section, section);
    std::mt19937 rng(11);
    std::normal_distribution<double> g(0.0, 1.0);
    double se = 0, seh = 0;
    const int trials = 400;
    for (int t = 0; t < trials; ++t) {
        std::vector<TangentPlane> moved = truth;
        for (int k = 0; k < 2; ++k) {
            const cv::Vec3d turn(1e-5 * g(rng), 1e-5 * g(rng), 1e-5 * g(rng));
            const cv::Vec3d shift(0.5 * g(rng), 0.5 * g(rng), 0.5 * g(rng));
            for (int i = 2 * k; i < 2 * k + 2; ++i) {
                TangentPlane& p = moved[static_cast<size_t>(i)];
                p.normal = cv::normalize(p.normal + turn.cross(p.normal));
                p.centre += shift;
                p.offsetMm = p.normal.dot(p.centre);
            }
        }
        const CylinderFit f = fitCylinderToTangentPlanes(moved, section);
        ASSERT_TRUE(f.ok);
        se += (f.radiusMm - 95.0) * (f.radiusMm - 95.0);
        seh += (axisHeightAt(f, section) - 250.0) * (axisHeightAt(f, section) - 250.0);
    }
    EXPECT_NEAR(reported.radiusMm / std::sqrt(se / trials), 1.0, 0.12);
    EXPECT_NEAR(reported.heightMm / std::sqrt(seh / trials), 1.0, 0.12);
}

}  // namespace
}  // namespace hotgauge::measure
