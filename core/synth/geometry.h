// Pure primitives of the synthetic renderer: ray/bar, ray/sphere, limb radiance, surface
// texture, hashing and sub-pixel sampling. No state; each is unit-tested on its own.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <opencv2/core.hpp>

#include "core/synth/scene.h"

namespace hotgauge::synth {

// Rays are origin + t * dir with dir of any non-zero length (t scales accordingly).
enum class BarPart : std::uint8_t { None = 0, Side = 1, Head = 2, Tail = 3 };

struct BarHit {
    BarPart part = BarPart::None;
    double t = 0.0;               // ray parameter of the first surface hit
    double axialMm = 0.0;         // s of the hit
    double cosEmission = 0.0;     // cosine between the outward normal and the direction to the eye
    cv::Vec3d radialMm{0, 0, 0};  // hit point minus its foot on the axis
};

// The parts of the ray/bar quadratic that depend only on the ray's origin (one per image).
struct BarRays {
    BarState bar;
    cv::Vec3d origin{0, 0, 0};
    cv::Vec3d w0{0, 0, 0};  // origin - axis point
    double s0 = 0.0;        // axial coordinate of the origin
    double k = 0.0;         // radius change per mm of s
    double r0 = 0.0;        // radius at s0
    double c = 0.0;         // constant term: |w0|^2 - s0^2 - r0^2
};
[[nodiscard]] BarRays prepareBarRays(const cv::Vec3d& origin, const BarState& bar);
[[nodiscard]] BarHit intersectBar(const BarRays& rays, const cv::Vec3d& dir);

// First hit of a ray from outside the bar on its lateral surface (cylinder or, with taper, cone)
// or on its flat end faces. A bar with present == false is never hit.
[[nodiscard]] BarHit intersectBar(const cv::Vec3d& origin, const cv::Vec3d& dir, const BarState& bar);

// Discriminant of ray vs. the infinite lateral surface, divided by |dir|^2: > 0 where the line
// crosses it, 0 on a tangent (the silhouette), < 0 where it misses.
[[nodiscard]] double barLineDiscriminant(const cv::Vec3d& origin, const cv::Vec3d& dir, const BarState& bar);

// Entry of a ray into a sphere; impact = distance of the line from the centre / radius.
struct SphereHit {
    bool hit = false;
    double tEnter = 0.0;
    double impact = 0.0;
};
[[nodiscard]] SphereHit intersectSphere(const cv::Vec3d& origin, const cv::Vec3d& dir,
                                        const cv::Vec3d& centre, double radius);

// Limb darkening: L = L0 (1 - u (1 - cos(emission angle))).
[[nodiscard]] inline double limbRadiance(double l0, double u, double cosEmission) {
    return l0 * (1.0 - u * (1.0 - std::clamp(cosEmission, 0.0, 1.0)));
}

// Opacity of a uniform spherical cloud along a ray of impact parameter b/r (chord / diameter).
[[nodiscard]] inline double sphereOpacity(double opacity, double impact) {
    return impact >= 1.0 ? 0.0 : opacity * std::sqrt(1.0 - impact * impact);
}

// Stateless hashing (splitmix64 finaliser) for reproducible randomness from the seed.
[[nodiscard]] inline std::uint64_t mixHash(std::uint64_t x) {
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
}
[[nodiscard]] inline std::uint64_t hashKey(std::uint64_t a, std::uint64_t b, std::uint64_t c = 0,
                                           std::uint64_t d = 0) {
    return mixHash(mixHash(mixHash(mixHash(a) ^ b) ^ c) ^ d);
}
// Uniform in [0, 1).
[[nodiscard]] inline double hashUnit(std::uint64_t h) { return static_cast<double>(h >> 11) * 0x1.0p-53; }

// Smooth value noise in [-1, 1] with unit lattice spacing (C1, cubic Hermite).
[[nodiscard]] double valueNoise(double x, double y, std::uint64_t seed);

// Scale texture of the bar surface in [-1, 1] (two octaves), parametrised by the material axial
// position (s - travel) and the arc length around the axis, both in units of scaleSizeMm.
[[nodiscard]] double scaleTexture(double axialMaterialMm, double arcMm, double scaleSizeMm,
                                  std::uint64_t seed);

// atan2 accurate to ~1e-5 rad; the texture needs speed, not the last digit.
[[nodiscard]] double fastAtan2(double y, double x);

// Sub-pixel sample `index` of `count` (offset from the pixel's top-left corner, in [0, 1)^2):
// a rank-1 lattice x = (i + 0.5) / n, y = frac((i g + 0.5) / n) with g coprime to n near
// n / golden ratio. Every sample has its own x and its own y, so an edge in any direction
// (also one aligned with the pixel grid) sees count coverage levels, not sqrt(count); both
// coordinates average to exactly 0.5, so the pixel's footprint is centred.
[[nodiscard]] cv::Point2d subsamplePosition(int index, int count);

// A pixel needs supersampling when its corners see different surfaces, or any corner is near a
// smooth limb (flag bit kNearLimbBit), where the radiance is not linear across the pixel.
inline constexpr std::uint32_t kNearLimbBit = 0x80000000u;
[[nodiscard]] inline bool isMixedPixel(std::uint32_t a, std::uint32_t b, std::uint32_t c, std::uint32_t d) {
    return a != b || a != c || a != d || ((a | b | c | d) & kNearLimbBit) != 0;
}

}  // namespace hotgauge::synth
