// Pure primitives of the synthetic renderer (see geometry.h).
#include "core/synth/geometry.h"

#include <limits>
#include <numeric>

namespace hotgauge::synth {

BarRays prepareBarRays(const cv::Vec3d& origin, const BarState& bar) {
    BarRays r;
    r.bar = bar;
    r.origin = origin;
    r.w0 = origin - bar.axisPointMm;
    r.s0 = r.w0.dot(bar.direction);
    r.k = bar.taperMmPerM * 0.5e-3;
    r.r0 = 0.5 * bar.diameterMm + r.k * r.s0;
    r.c = r.w0.dot(r.w0) - r.s0 * r.s0 - r.r0 * r.r0;
    return r;
}

// |w|^2 - s^2 = R(s)^2 with w the ray point minus the axis point, s = w . axis and
// R(s) = D/2 + k s is quadratic in t for a cylinder and a cone: a t^2 + 2 halfB t + c = 0.
BarHit intersectBar(const BarRays& rays, const cv::Vec3d& dir) {
    BarHit best;
    const BarState& bar = rays.bar;
    if (!bar.present) return best;
    const cv::Vec3d& ax = bar.direction;
    const double sd = dir.dot(ax);
    const double dd = dir.dot(dir);
    const double k = rays.k;
    double bestT = std::numeric_limits<double>::infinity();

    const double a = dd - sd * sd * (1.0 + k * k);
    const double halfB = rays.w0.dot(dir) - rays.s0 * sd - rays.r0 * k * sd;
    if (a > 1e-12 * dd) {
        const double disc = halfB * halfB - a * rays.c;
        if (disc >= 0.0) {
            const double t = (-halfB - std::sqrt(disc)) / a;
            const double s = rays.s0 + t * sd;
            if (t > 0.0 && s >= bar.tailMm && s <= bar.headMm && bar.diameterAt(s) > 0.0) {
                bestT = t;
                best.part = BarPart::Side;
                best.t = t;
                best.axialMm = s;
            }
        }
    }
    // The frustum is convex: a ray from outside meets either the lateral surface within the
    // bar's length or an end face first.
    if (std::isfinite(bar.headMm) && std::abs(sd) > 1e-12 * std::sqrt(dd)) {
        const double faces[2] = {bar.headMm, bar.tailMm};
        for (int f = 0; f < 2; ++f) {
            const double t = (faces[f] - rays.s0) / sd;
            if (!(t > 0.0 && t < bestT)) continue;
            const cv::Vec3d radial = rays.w0 + t * dir - faces[f] * ax;
            const double r = 0.5 * bar.diameterAt(faces[f]);
            if (radial.dot(radial) <= r * r) {
                bestT = t;
                best.part = f == 0 ? BarPart::Head : BarPart::Tail;
                best.t = t;
                best.axialMm = faces[f];
            }
        }
    }
    if (best.part == BarPart::None) return best;
    best.radialMm = rays.w0 + best.t * dir - best.axialMm * ax;
    const double invLen = 1.0 / std::sqrt(dd);
    if (best.part == BarPart::Side) {
        const double rho = std::sqrt(best.radialMm.dot(best.radialMm));
        // Outward normal of rho - R(s) = 0: radial unit minus k along the axis.
        const cv::Vec3d n =
            (best.radialMm * (1.0 / std::max(rho, 1e-12)) - k * ax) * (1.0 / std::sqrt(1.0 + k * k));
        best.cosEmission = -n.dot(dir) * invLen;
    } else {
        const double sign = best.part == BarPart::Head ? 1.0 : -1.0;
        best.cosEmission = -sign * ax.dot(dir) * invLen;
    }
    return best;
}

BarHit intersectBar(const cv::Vec3d& origin, const cv::Vec3d& dir, const BarState& bar) {
    return intersectBar(prepareBarRays(origin, bar), dir);
}

double barLineDiscriminant(const cv::Vec3d& origin, const cv::Vec3d& dir, const BarState& bar) {
    const BarRays r = prepareBarRays(origin, bar);
    const double sd = dir.dot(bar.direction);
    const double dd = dir.dot(dir);
    const double a = dd - sd * sd * (1.0 + r.k * r.k);
    const double halfB = r.w0.dot(dir) - r.s0 * sd - r.r0 * r.k * sd;
    return (halfB * halfB - a * r.c) / dd;
}

SphereHit intersectSphere(const cv::Vec3d& origin, const cv::Vec3d& dir, const cv::Vec3d& centre,
                          double radius) {
    SphereHit h;
    const cv::Vec3d oc = origin - centre;
    const double a = dir.dot(dir);
    const double halfB = oc.dot(dir);
    const double c = oc.dot(oc) - radius * radius;
    const double disc = halfB * halfB - a * c;
    if (disc < 0.0) return h;
    const double sq = std::sqrt(disc);
    const double tFar = (-halfB + sq) / a;
    if (tFar <= 0.0) return h;
    h.hit = true;
    h.tEnter = std::max(0.0, (-halfB - sq) / a);
    const double dist2 = std::max(0.0, oc.dot(oc) - halfB * halfB / a);
    h.impact = std::sqrt(dist2) / radius;
    return h;
}

namespace {

inline double latticeValue(std::int64_t ix, std::int64_t iy, std::uint64_t seed) {
    const std::uint64_t h = mixHash(seed ^ (static_cast<std::uint64_t>(ix) * 0x9E3779B185EBCA87ull) ^
                                    (static_cast<std::uint64_t>(iy) * 0xC2B2AE3D27D4EB4Full));
    return hashUnit(h) * 2.0 - 1.0;
}

}  // namespace

double valueNoise(double x, double y, std::uint64_t seed) {
    const double fx = std::floor(x), fy = std::floor(y);
    const auto ix = static_cast<std::int64_t>(fx), iy = static_cast<std::int64_t>(fy);
    const double u = x - fx, v = y - fy;
    const double su = u * u * (3.0 - 2.0 * u), sv = v * v * (3.0 - 2.0 * v);
    const double v00 = latticeValue(ix, iy, seed), v10 = latticeValue(ix + 1, iy, seed);
    const double v01 = latticeValue(ix, iy + 1, seed), v11 = latticeValue(ix + 1, iy + 1, seed);
    const double top = v00 + su * (v10 - v00);
    const double bottom = v01 + su * (v11 - v01);
    return top + sv * (bottom - top);
}

double scaleTexture(double axialMaterialMm, double arcMm, double scaleSizeMm, std::uint64_t seed) {
    const double inv = 1.0 / std::max(scaleSizeMm, 1e-6);
    const double x = axialMaterialMm * inv, y = arcMm * inv;
    return 0.7 * valueNoise(x, y, seed) + 0.3 * valueNoise(2.3 * x + 11.1, 2.3 * y + 7.7, seed + 1);
}

cv::Point2d subsamplePosition(int index, int count) {
    const int n = std::max(1, count);
    int g = std::max(1, static_cast<int>(std::lround(n / 1.6180339887498949)));
    while (std::gcd(g, n) != 1) ++g;
    const int k = index % n;
    const long long yi = (static_cast<long long>(k) * g) % n;
    return {(k + 0.5) / n, (static_cast<double>(yi) + 0.5) / n};
}

double fastAtan2(double y, double x) {
    const double ax = std::abs(x), ay = std::abs(y);
    const double mx = std::max(ax, ay);
    if (mx == 0.0) return 0.0;
    const double a = std::min(ax, ay) / mx;
    const double s = a * a;
    // Minimax polynomial for atan on [0, 1].
    double r =
        ((((-0.0117212 * s + 0.05265332) * s - 0.11643287) * s + 0.19354346) * s - 0.33262347) * s * a +
        0.99997726 * a;
    if (ay > ax) r = 1.57079632679489662 - r;
    if (x < 0.0) r = 3.14159265358979324 - r;
    return y < 0.0 ? -r : r;
}

}  // namespace hotgauge::synth
