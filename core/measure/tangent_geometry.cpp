// Tangent planes of silhouette edges and the cylinder tangent to them (linear least squares).
#include "core/measure/tangent_geometry.h"

#include <Eigen/Dense>
#include <cmath>
#include <vector>

namespace hotgauge::measure {

namespace {

Eigen::Vector3d toEigen(const cv::Vec3d& v) { return {v[0], v[1], v[2]}; }
cv::Vec3d toCv(const Eigen::Vector3d& v) { return {v[0], v[1], v[2]}; }

}  // namespace

TangentPlane fitTangentPlane(const cv::Vec3d& centre, std::span<const cv::Vec3d> rayDirections,
                             const cv::Vec3d& insideDirection) {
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
    }
    return true;
}

}  // namespace hotgauge::measure
