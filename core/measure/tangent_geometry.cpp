// Tangent planes of silhouette edges and the cylinder tangent to them (linear least squares).
#include "core/measure/tangent_geometry.h"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

namespace hotgauge::measure {

namespace {

Eigen::Vector3d toEigen(const cv::Vec3d& v) { return {v[0], v[1], v[2]}; }
cv::Vec3d toCv(const Eigen::Vector3d& v) { return {v[0], v[1], v[2]}; }

// The plane's tilt axes and the covariance of its two tilts: a ray u_i strays n . u_i from the
// plane, and tilting n by (alpha, beta) changes that by alpha tilt[0] . u_i + beta tilt[1] . u_i,
// so (alpha, beta) are a linear least-squares fit with rows J_i = (tilt[0] . u_i, tilt[1] . u_i):
// covariance (J^T J)^-1 J^T V J (J^T J)^-1 for rays of variances V (the fit is unweighted), or
// s^2 (J^T J)^-1 with s^2 the rays' scatter about the plane (N - 2 degrees of freedom).
void tiltCovariance(std::span<const cv::Vec3d> rays, std::span<const double> variances,
                    const Eigen::Vector3d& n, TangentPlane& p) {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const cv::Vec3d& d : rays) mean += toEigen(d).normalized();
    const Eigen::Vector3d e1 = (mean - mean.dot(n) * n).normalized();
    const Eigen::Vector3d e2 = n.cross(e1);
    p.tilt[0] = toCv(e1);
    p.tilt[1] = toCv(e2);
    const auto count = static_cast<double>(rays.size());
    if (rays.size() < 3) return;
    const bool given = variances.size() == rays.size();
    Eigen::Matrix2d JtJ = Eigen::Matrix2d::Zero(), JtVJ = Eigen::Matrix2d::Zero();
    double ss = 0.0;
    for (std::size_t i = 0; i < rays.size(); ++i) {
        const Eigen::Vector3d u = toEigen(rays[i]).normalized();
        const Eigen::Vector2d j(e1.dot(u), e2.dot(u));
        JtJ += j * j.transpose();
        if (given) JtVJ += variances[i] * j * j.transpose();
        ss += n.dot(u) * n.dot(u);
    }
    const Eigen::Matrix2d inv = JtJ.inverse();
    const Eigen::Matrix2d c =
        given ? Eigen::Matrix2d(inv * JtVJ * inv) : Eigen::Matrix2d(ss / (count - 2.0) * inv);
    p.tiltCovariance = cv::Matx22d(c(0, 0), c(0, 1), c(1, 0), c(1, 1));
}

}  // namespace

TangentPlane fitTangentPlane(const cv::Vec3d& centre, std::span<const cv::Vec3d> rayDirections,
                             const cv::Vec3d& insideDirection, std::span<const double> rayVariances) {
    TangentPlane p;
    if (rayDirections.size() < 2) return p;
    Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
    for (const cv::Vec3d& d : rayDirections) {
        const Eigen::Vector3d u = toEigen(d).normalized();
        S += u * u.transpose();
    }
    // The normal is orthogonal to every ray: the eigenvector of the smallest eigenvalue.
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(S);
    Eigen::Vector3d n = es.eigenvectors().col(0);
    if (n.dot(toEigen(insideDirection)) < 0) n = -n;
    p.normal = toCv(n);
    p.offsetMm = p.normal.dot(centre);
    p.rays = static_cast<int>(rayDirections.size());
    p.rmsRadians = std::sqrt(std::max(0.0, es.eigenvalues()[0]) / static_cast<double>(rayDirections.size()));
    p.centre = centre;
    tiltCovariance(rayDirections, rayVariances, n, p);
    return p;
}

CylinderFit fitCylinderToTangentPlanes(std::span<const TangentPlane> planes, const cv::Vec3d& reference) {
    CylinderFit fit;
    const int m = static_cast<int>(planes.size());
    if (m < 3) return fit;
    Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
    for (const TangentPlane& p : planes) {
        const Eigen::Vector3d n = toEigen(p.normal);
        S += n * n.transpose();
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(S);
    Eigen::Vector3d a = es.eigenvectors().col(0);
    // Keep the axis direction's sign stable (towards +y, else +x) so results compare over frames.
    if (a.y() < 0 || (std::abs(a.y()) < 1e-12 && a.x() < 0)) a = -a;
    // Cross-section basis (u, v) orthogonal to the axis, through the reference point.
    const Eigen::Vector3d helper =
        std::abs(a.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
    const Eigen::Vector3d u = (helper - helper.dot(a) * a).normalized();
    const Eigen::Vector3d v = a.cross(u);
    const Eigen::Vector3d ref = toEigen(reference);
    // Plane i in the cross-section: n_i . (ref + x u + y v) - offset_i = R, n_i projected.
    // The engine fits 4 planes per cylinder, several cylinders per pair: the system lives on the
    // stack (more than kStackPlanes planes, from other callers, on the heap). Maps of dynamic
    // matrices over aligned storage evaluate as Eigen::MatrixXd / VectorXd did, bit for bit
    // (the same product kernels; the solve's right-hand side and the residual are formed in two
    // steps because Eigen's one-expression forms made heap temporaries).
    constexpr int kStackPlanes = 16;
    const int cap = m <= kStackPlanes ? kStackPlanes : (m + 7) / 8 * 8;  // keeps b and r aligned
    alignas(EIGEN_MAX_ALIGN_BYTES) double stack[kStackPlanes * 5];
    std::vector<double, Eigen::aligned_allocator<double>> heap;
    double* buf = stack;
    if (m > kStackPlanes) heap.resize(static_cast<size_t>(cap) * 5), buf = heap.data();
    using MapMatrix = Eigen::Map<Eigen::MatrixXd, Eigen::AlignedMax>;
    using MapVector = Eigen::Map<Eigen::VectorXd, Eigen::AlignedMax>;
    MapMatrix A(buf, m, 3);
    MapVector b(buf + 3 * cap, m);
    for (int i = 0; i < m; ++i) {
        Eigen::Vector3d n = toEigen(planes[i].normal);
        n -= n.dot(a) * a;
        const double len = n.norm();
        if (len < 1e-9) return fit;
        n /= len;
        const double off = planes[i].offsetMm / len;
        A(i, 0) = n.dot(u);
        A(i, 1) = n.dot(v);
        A(i, 2) = -1.0;
        b(i) = off - n.dot(ref);
    }
    const Eigen::Matrix3d AtA = A.transpose() * A;
    Eigen::FullPivLU<Eigen::Matrix3d> lu(AtA);
    if (!lu.isInvertible()) return fit;
    const Eigen::Vector3d atb = A.transpose() * b;
    const Eigen::Vector3d x = lu.solve(atb);
    const Eigen::Matrix3d cov = lu.inverse();
    const Eigen::Vector3d centre = ref + x[0] * u + x[1] * v;
    fit.axisDirection = toCv(a);
    fit.axisPoint = toCv(centre);
    fit.radiusMm = x[2];
    MapVector r(buf + 4 * cap, m);
    r.noalias() = A * x;
    r -= b;
    fit.residualMm = std::sqrt(r.squaredNorm() / m);
    fit.radiusSensitivity = std::sqrt(std::max(0.0, cov(2, 2)));
    // z of the centre = ref.z + x0 u.z + x1 v.z
    const Eigen::Vector2d g(u.z(), v.z());
    fit.heightSensitivity = std::sqrt(std::max(0.0, g.dot(cov.topLeftCorner<2, 2>() * g)));
    fit.ok = std::isfinite(fit.radiusMm) && fit.radiusMm > 0.0;
    return fit;
}

double axisHeightAt(const CylinderFit& fit, const cv::Vec3d& section) {
    const cv::Vec3d a = fit.axisDirection;
    return (fit.axisPoint + ((section - fit.axisPoint).dot(a)) * a)[2];
}

namespace {

constexpr std::size_t kMaxSigmaPlanes = 8;

// The derivatives of the fitted radius and axis height at `section` in one parameter, by central
// differences: `move(tilted, step)` changes the planes (copies of `planes`) by `step` of it.
// False when a moved fit fails.
template <class Move>
bool centralDifference(std::span<const TangentPlane> planes, const cv::Vec3d& reference,
                       const cv::Vec3d& section, double step, Move&& move, double& dR, double& dH) {
    std::array<TangentPlane, kMaxSigmaPlanes> tilted;
    const std::size_t m = std::min(planes.size(), kMaxSigmaPlanes);
    CylinderFit f[2];
    for (int sgn = 0; sgn < 2; ++sgn) {
        std::copy_n(planes.begin(), m, tilted.begin());
        move(std::span<TangentPlane>(tilted.data(), m), sgn ? step : -step);
        f[sgn] = fitCylinderToTangentPlanes(std::span<const TangentPlane>(tilted.data(), m), reference);
        if (!f[sgn].ok) return false;
    }
    dR = (f[1].radiusMm - f[0].radiusMm) / (2 * step);
    dH = (axisHeightAt(f[1], section) - axisHeightAt(f[0], section)) / (2 * step);
    return true;
}

// A plane turned about its centre: the normal by `turn` (a small rotation vector, world axes).
void turnPlane(TangentPlane& p, const cv::Vec3d& turn) {
    p.normal = cv::normalize(p.normal + turn.cross(p.normal));
    p.offsetMm = p.normal.dot(p.centre);
}

}  // namespace

CylinderSigma cylinderSigma(std::span<const TangentPlane> planes, const cv::Vec3d& reference,
                            const cv::Vec3d& section, std::span<const TiltCrossCovariance> cross) {
    constexpr double kStepRad = 1e-6;  // ~0.005 mm at 5 m: linear, far above rounding
    const std::size_t m = std::min(planes.size(), kMaxSigmaPlanes);
    std::array<cv::Vec2d, kMaxSigmaPlanes> gR, gH;  // derivatives in each plane's two tilts
    for (std::size_t i = 0; i < m; ++i)
        for (int t = 0; t < 2; ++t) {
            auto tilt = [&](std::span<TangentPlane> q, double step) {
                q[i].normal = cv::normalize(planes[i].normal + step * planes[i].tilt[t]);
                q[i].offsetMm = q[i].normal.dot(planes[i].centre);
            };
            if (!centralDifference(planes, reference, section, kStepRad, tilt, gR[i][t], gH[i][t]))
                return {std::nan(""), std::nan("")};
        }
    double vR = 0.0, vH = 0.0;
    for (std::size_t i = 0; i < m; ++i) {
        vR += gR[i].dot(planes[i].tiltCovariance * gR[i]);
        vH += gH[i].dot(planes[i].tiltCovariance * gH[i]);
    }
    for (const TiltCrossCovariance& c : cross) {
        const auto a = static_cast<std::size_t>(c.a), b = static_cast<std::size_t>(c.b);
        if (a >= m || b >= m) continue;
        vR += 2.0 * gR[a].dot(c.covariance * gR[b]);
        vH += 2.0 * gH[a].dot(c.covariance * gH[b]);
    }
    return {std::sqrt(std::max(0.0, vR)), std::sqrt(std::max(0.0, vH))};
}

CylinderSigma cameraPoseSigma(std::span<const TangentPlane> planes, std::span<const int> cameraOfPlane,
                              const cv::Matx<double, 12, 12>& poseCovariance, const cv::Vec3d& reference,
                              const cv::Vec3d& section) {
    constexpr double kStep[2] = {1e-6, 1e-3};  // rad, mm
    cv::Vec<double, 12> gR, gH;                // derivatives in both cameras' six pose parameters
    for (int p = 0; p < 12; ++p) {
        const int k = p / 6, j = p % 6;
        auto move = [&](std::span<TangentPlane> q, double step) {
            cv::Vec3d v(0, 0, 0);
            v[j % 3] = step;
            for (std::size_t i = 0; i < q.size(); ++i) {
                if (cameraOfPlane[i] != k) continue;
                if (j < 3)
                    turnPlane(q[i], v);
                else
                    q[i].centre += v, q[i].offsetMm = q[i].normal.dot(q[i].centre);
            }
        };
        if (!centralDifference(planes, reference, section, kStep[j / 3], move, gR[p], gH[p]))
            return {std::nan(""), std::nan("")};
    }
    return {std::sqrt(std::max(0.0, gR.dot(poseCovariance * gR))),
            std::sqrt(std::max(0.0, gH.dot(poseCovariance * gH)))};
}

PairSigma pairSigma(std::span<const TangentPlane, 4> planes, std::span<const TiltCrossCovariance> cross,
                    const cv::Matx<double, 12, 12>& poseCovariance, const cv::Vec3d& point) {
    constexpr int kCameraOfPlane[4] = {0, 0, 1, 1};
    PairSigma out;
    out.edges = cylinderSigma(planes, point, point, cross);
    out.calibration = cameraPoseSigma(planes, kCameraOfPlane, poseCovariance, point, point);
    out.total = {std::hypot(out.edges.radiusMm, out.calibration.radiusMm),
                 std::hypot(out.edges.heightMm, out.calibration.heightMm)};
    return out;
}

bool tangentPlanesFrom(const cv::Vec3d& centre, const cv::Vec3d& axisPoint, const cv::Vec3d& axisDirection,
                       double radiusMm, TangentPlane out[2]) {
    const cv::Vec3d a = cv::normalize(axisDirection);
    cv::Vec3d q = centre - axisPoint;
    q -= q.dot(a) * a;  // the centre's offset from the axis, in the cross-section
    const double L = cv::norm(q);
    if (L <= radiusMm) return false;
    const cv::Vec3d qh = q / L, w = a.cross(qh);
    const double phiT = std::acos(radiusMm / L);
    for (int k = 0; k < 2; ++k) {
        const double ph = k == 0 ? phiT : -phiT;
        const cv::Vec3d radial = std::cos(ph) * qh + std::sin(ph) * w;  // towards the tangent point
        out[k].normal = -radial;                                        // the axis lies on the positive side
        out[k].offsetMm = out[k].normal.dot(axisPoint + radiusMm * radial);
        out[k].rmsRadians = 0.0;
        out[k].rays = 0;
        out[k].centre = centre;
    }
    return true;
}

}  // namespace hotgauge::measure
