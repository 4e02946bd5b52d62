// The synthetic renderer (see renderer.h): scene tracing per ray, pixel assembly with
// supersampling of mixed pixels, optics blur and the sensor model.
#include "core/synth/renderer.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <mutex>
#include <opencv2/imgproc.hpp>

#include "core/synth/geometry.h"

namespace hotgauge::synth {

namespace {

constexpr double kPi = 3.14159265358979324;
constexpr std::uint32_t kIdFloor = 1, kIdRoller = 2, kIdBarSide = 3, kIdHead = 4, kIdTail = 5, kIdBlack = 6,
                        kIdWhite = 7;
constexpr int kMaxSteamBits = 23;     // id bits 8..30
constexpr double kNearLimbCos = 0.3;  // limb darkening is strongly non-linear below this
// What a pixel's mean may be off by when it is taken from its corners inside a darkened limb
// (fraction of full scale): beyond it the pixel is supersampled (makeContext, limbCurvature).
constexpr double kLimbCornerTolerance = 2.5e-4;
constexpr double kTableHalfWidthMm = 1500.0;
// Calibration lighting: reflectances of the board's inks, the floor plates and the rollers.
constexpr double kBlackInk = 0.06, kFloorAlbedo = 0.3, kRollerAlbedo = 0.45;

// Everything a ray needs, prepared once per image.
struct TraceContext {
    cv::Vec3d eye;
    // bar
    bool bar = false;
    BarState barState;
    BarRays barRays;
    double barMaxRadiusMm = 0;
    cv::Vec3d barAcross, up{0, 0, 1};
    double barL0 = 0, limbU = 0, contrast = 0, scaleSizeMm = 25;
    std::uint64_t textureSeed = 0;
    bool flagLimb = false;
    // Across a cylinder's image the emission cosine is sqrt(1 - (y / rho)^2), y the distance from
    // the axis' image and rho the apparent radius (px): L'' = -u L0 / (rho^2 cos^3), and the mean
    // of a pixel's four corners misses its mean by about |L''| / 12. A ray is flagged near the limb
    // when that exceeds kLimbCornerTolerance: cos^3 rho^2 < limbCurvature = u L0 / (12 tol). On a
    // bar of 6 px that is every pixel of it (their corner means were up to 0.025 too dark at
    // u 0.6); on 190 mm at 2.7K the outer ~10 % of each half. pxPerRadian 0: cos < kNearLimbCos only.
    double limbCurvature = 0, pxPerRadian = 0;
    // board
    bool board = false;
    cv::Matx33d worldToBoard;
    cv::Vec3d boardOrigin;
    double squareMm = 80, bx0 = 0, bx1 = 0, by0 = 0, by1 = 0, gridX1 = 0, gridY1 = 0;
    // floor and rollers
    double floorZ = -200, floorL = 0.04, glow = 0, invGlowFalloff = 1.0 / 400;
    bool rollers = false;
    double rollerPitch = 1000, rollerR = 125, rollerL = 0.07;
    cv::Vec3d tableOrigin, tableAlong, tableAcross;
    double eyeAlong = 0, eyeAcross = 0;  // eye in table coordinates
    bool ambientLit = false;
    double ambient = 0.5;
    // steam
    std::vector<SteamBlob> steam;
    double steamOpacity = 0, steamL = 0;
};

TraceContext makeContext(const SceneSpec& spec, const Exposure& ex, const cv::Vec3d& eye) {
    TraceContext c;
    c.eye = eye;
    const double yaw = spec.bar.yawDeg * kPi / 180.0;
    c.tableAlong = cv::Vec3d(std::sin(yaw), std::cos(yaw), 0.0);
    c.tableAcross = cv::Vec3d(std::cos(yaw), -std::sin(yaw), 0.0);
    c.tableOrigin = cv::Vec3d(spec.bar.axisXMm, spec.bar.axisYMm, 0.0);
    c.bar = ex.bar.present && !ex.ambientLit;
    c.barState = ex.bar;
    c.barRays = prepareBarRays(eye, c.barState);
    // Largest radius within 30 m of the axis point: bounds the bar for tile culling.
    c.barMaxRadiusMm = 0.5 * (std::abs(c.barState.diameterMm) + std::abs(c.barState.taperMmPerM) * 30.0);
    c.barAcross = c.tableAcross;
    c.barL0 = spec.bar.radiance;
    c.limbU = spec.bar.limbDarkening;
    c.contrast = spec.bar.scaleContrast;
    c.scaleSizeMm = spec.bar.scaleSizeMm;
    c.textureSeed = mixHash(spec.seed ^ 0x5CA1Eull);
    c.flagLimb = c.limbU > 0.0;
    c.limbCurvature = c.limbU * c.barL0 / (12.0 * kLimbCornerTolerance);
    c.board = ex.hasBoard;
    if (c.board) {
        c.worldToBoard = ex.boardToWorld.R.t();
        c.boardOrigin = ex.boardToWorld.t;
        const BoardSpec& b = spec.board;
        c.squareMm = b.squareMm;
        c.bx0 = -b.squareMm - b.marginMm;
        c.bx1 = b.innerCornersX * b.squareMm + b.marginMm;
        c.by0 = -b.squareMm - b.marginMm;
        c.by1 = b.innerCornersY * b.squareMm + b.marginMm;
        c.gridX1 = b.innerCornersX * b.squareMm;
        c.gridY1 = b.innerCornersY * b.squareMm;
    }
    c.floorZ = spec.floor.zMm;
    c.floorL = spec.floor.radiance;
    c.glow = c.bar ? spec.floor.glow : 0.0;
    c.invGlowFalloff = 1.0 / std::max(spec.floor.glowFalloffMm, 1e-3);
    c.rollers = spec.floor.rollerPitchMm > 0.0 && spec.floor.rollerWidthMm > 0.0;
    c.rollerPitch = spec.floor.rollerPitchMm;
    c.rollerR = 0.5 * spec.floor.rollerWidthMm;
    c.rollerL = spec.floor.rollerRadiance;
    c.eyeAlong = (eye - c.tableOrigin).dot(c.tableAlong);
    c.eyeAcross = (eye - c.tableOrigin).dot(c.tableAcross);
    c.ambientLit = ex.ambientLit;
    c.ambient = spec.calibration.ambientRadiance;
    c.steam = ex.steam;
    if (c.steam.size() > static_cast<size_t>(kMaxSteamBits)) c.steam.resize(kMaxSteamBits);
    c.steamOpacity = std::clamp(spec.steam.opacity, 0.0, 1.0);
    c.steamL = spec.steam.radiance;
    return c;
}

// Glow of the bar on a nearby surface point. The irradiance of a long line source at height h on
// a plane falls as 1 / (1 + (x / h)^2); with h = glowFalloffMm it halves glowFalloffMm from the
// bar's skin, and it costs one division per ray.
double glowAt(const TraceContext& c, const cv::Vec3d& p) {
    if (c.glow <= 0.0) return 0.0;
    const BarState& b = c.barState;
    const cv::Vec3d w = p - b.axisPointMm;
    const double s = w.dot(b.direction);
    const cv::Vec3d radial = w - s * b.direction;
    const double sc = std::clamp(s, b.tailMm, b.headMm);
    const double dr = std::max(0.0, std::sqrt(radial.dot(radial)) - 0.5 * b.diameterAt(sc));
    const double ds = s - sc;
    const double dist = ds == 0.0 ? dr : std::sqrt(dr * dr + ds * ds);
    const double x = dist * c.invGlowFalloff;
    return c.glow / (1.0 + x * x);
}

double barRadiance(const TraceContext& c, const BarHit& h) {
    const BarState& b = c.barState;
    double tex = 0.0;
    if (c.contrast != 0.0) {
        const double across = h.radialMm.dot(c.barAcross), upward = h.radialMm.dot(c.up);
        if (h.part == BarPart::Side) {
            // Angle 0 at the top: the seam at +-pi lies underneath, out of every camera's view.
            const double arc = fastAtan2(across, upward) * 0.5 * b.diameterAt(h.axialMm);
            tex = scaleTexture(h.axialMm - b.travelMm, arc, c.scaleSizeMm, c.textureSeed);
        } else {
            tex = scaleTexture(across, upward, c.scaleSizeMm, c.textureSeed + 7);
        }
    }
    return limbRadiance(c.barL0, c.limbU, h.cosEmission) * (1.0 + c.contrast * tex);
}

// The corner-mean criterion of TraceContext::limbCurvature at one bar hit.
bool limbCurved(const TraceContext& c, const BarHit& h, const cv::Vec3d& d) {
    const double rho = c.pxPerRadian * 0.5 * c.barState.diameterAt(h.axialMm) / (h.t * std::sqrt(d.dot(d)));
    const double cs = std::max(h.cosEmission, 0.0);
    return cs * cs * cs * rho * rho < c.limbCurvature;
}

// What a tile of rays can hit (conservative): the bar, and which steam blobs.
struct TileMask {
    bool bar = true;
    std::uint32_t steam = ~0u;
};

RaySample trace(const TraceContext& c, const cv::Vec3d& d, const TileMask& mask = {}) {
    const cv::Vec3d& o = c.eye;
    double tHit = std::numeric_limits<double>::infinity();
    double L = 0.0;
    std::uint32_t id = 0;

    if (c.bar && mask.bar) {
        const BarHit h = intersectBar(c.barRays, d);
        if (h.part != BarPart::None) {
            tHit = h.t;
            L = barRadiance(c, h);
            id = h.part == BarPart::Side ? kIdBarSide : h.part == BarPart::Head ? kIdHead : kIdTail;
            if (c.flagLimb && (h.cosEmission < kNearLimbCos || (c.pxPerRadian > 0.0 && limbCurved(c, h, d))))
                id |= kNearLimbBit;
        }
    }
    if (c.board) {
        const cv::Vec3d ob = c.worldToBoard * (o - c.boardOrigin);
        const cv::Vec3d db = c.worldToBoard * d;
        if (db[2] != 0.0) {
            const double t = -ob[2] / db[2];
            if (t > 0.0 && t < tHit) {
                const double bx = ob[0] + t * db[0], by = ob[1] + t * db[1];
                if (bx >= c.bx0 && bx <= c.bx1 && by >= c.by0 && by <= c.by1) {
                    tHit = t;
                    const double sx = bx / c.squareMm, sy = by / c.squareMm;
                    bool black = false;
                    if (bx >= -c.squareMm && bx < c.gridX1 && by >= -c.squareMm && by < c.gridY1) {
                        const auto i = static_cast<std::int64_t>(std::floor(sx)) + 1;
                        const auto j = static_cast<std::int64_t>(std::floor(sy)) + 1;
                        black = ((i + j) & 1) == 0;
                    }
                    id = black ? kIdBlack : kIdWhite;
                    L = c.ambient * (black ? kBlackInk : 1.0);
                }
            }
        }
    }
    if (d[2] < 0.0) {
        if (c.rollers) {
            // Rollers across the table, half sunk: axis on the floor plane, tops r above it.
            const double so = c.eyeAlong, qo = c.eyeAcross, zo = o[2];
            const double sdir = d.dot(c.tableAlong), qd = d.dot(c.tableAcross), zd = d[2];
            const double invZd = 1.0 / zd;
            const double tTop = (c.floorZ + c.rollerR - zo) * invZd;
            const double tBottom = (c.floorZ - zo) * invZd;
            if (tBottom > 0.0 && tTop < tHit) {
                const double sA = so + std::max(tTop, 0.0) * sdir, sB = so + tBottom * sdir;
                const double smin = std::min(sA, sB) - c.rollerR, smax = std::max(sA, sB) + c.rollerR;
                const auto k0 = static_cast<std::int64_t>(std::ceil(smin / c.rollerPitch));
                const auto k1 = std::min<std::int64_t>(
                    static_cast<std::int64_t>(std::floor(smax / c.rollerPitch)), k0 + 16);
                const double a = sdir * sdir + zd * zd;
                for (std::int64_t k = k0; k <= k1; ++k) {
                    const double ds0 = so - k * c.rollerPitch, dz0 = zo - c.floorZ;
                    const double hb = ds0 * sdir + dz0 * zd;
                    const double cc = ds0 * ds0 + dz0 * dz0 - c.rollerR * c.rollerR;
                    const double disc = hb * hb - a * cc;
                    if (disc < 0.0) continue;
                    const double t = (-hb - std::sqrt(disc)) / a;
                    if (!(t > 0.0 && t < tHit) || std::abs(qo + t * qd) > kTableHalfWidthMm) continue;
                    const double nz = (dz0 + t * zd) / c.rollerR;  // upward part of the normal
                    if (nz < 0.0) continue;                        // below the floor plane
                    tHit = t;
                    id = kIdRoller;
                    L = c.ambientLit ? c.ambient * kRollerAlbedo * (0.7 + 0.3 * nz)
                                     : c.rollerL * (0.7 + 0.3 * nz) + glowAt(c, o + t * d);
                }
            }
        }
        const double t = (c.floorZ - o[2]) / d[2];
        if (t > 0.0 && t < tHit) {
            tHit = t;
            id = kIdFloor;
            L = c.ambientLit ? c.ambient * kFloorAlbedo : c.floorL + glowAt(c, o + t * d);
        }
    }
    if (!c.steam.empty()) {
        // Composite the clouds in front of the surface, farthest first.
        struct Layer {
            double t, alpha;
        };
        Layer layers[kMaxSteamBits];
        int n = 0;
        for (size_t k = 0; k < c.steam.size(); ++k) {
            if (!(mask.steam & (1u << k))) continue;
            const SphereHit s = intersectSphere(o, d, c.steam[k].centreMm, c.steam[k].radiusMm);
            if (!s.hit || s.tEnter >= tHit) continue;
            layers[n++] = {s.tEnter, sphereOpacity(c.steamOpacity, s.impact)};
            id |= 1u << (8 + k);
        }
        std::sort(layers, layers + n, [](const Layer& x, const Layer& y) { return x.t > y.t; });
        for (int k = 0; k < n; ++k) L = L * (1.0 - layers[k].alpha) + layers[k].alpha * c.steamL;
    }
    return {static_cast<float>(L), id};
}

inline cv::Vec3d cornerDirection(const cv::Matx33d& camToWorld, double xn, double yn) {
    return camToWorld * cv::Vec3d(xn, yn, 1.0);
}

// Inverse of the standard normal CDF at (k + 0.5) / n: a table that turns random bits into
// Gaussian noise fast (tails clipped at ~3.5 sigma, variance 0.998).
constexpr int kNormalTableBits = 12;
const std::vector<float>& normalTable() {
    static const std::vector<float> table = [] {
        const int n = 1 << kNormalTableBits;
        std::vector<float> t(n);
        for (int k = 0; k < n; ++k) {
            const double p = (k + 0.5) / n;
            double lo = -10.0, hi = 10.0;
            for (int it = 0; it < 80; ++it) {
                const double mid = 0.5 * (lo + hi);
                (0.5 * std::erfc(-mid / std::sqrt(2.0)) < p ? lo : hi) = mid;
            }
            t[k] = static_cast<float>(0.5 * (lo + hi));
        }
        return t;
    }();
    return table;
}

}  // namespace

Exposure recordingExposure(const SceneSpec& spec, double timeS) {
    Exposure e;
    e.bar = barStateAt(spec, timeS);
    e.steam = steamAt(spec, timeS);
    return e;
}

Exposure boardExposure(const Pose& boardToWorld) {
    Exposure e;
    e.bar.present = false;
    e.hasBoard = true;
    e.boardToWorld = boardToWorld;
    e.ambientLit = true;
    return e;
}

RaySample traceRay(const SceneSpec& spec, const Exposure& exposure, const cv::Vec3d& eye,
                   const cv::Vec3d& dirWorld) {
    return trace(makeContext(spec, exposure, eye), dirWorld);
}

void applyOpticsBlur(const cv::Mat& radiance, double sigmaPx, cv::Mat& out) {
    CV_Assert(radiance.type() == CV_32F);
    if (sigmaPx <= 0.0) {
        radiance.copyTo(out);
        return;
    }
    cv::GaussianBlur(radiance, out, cv::Size(0, 0), sigmaPx, sigmaPx, cv::BORDER_REFLECT);
}

cv::Mat applyOpticsBlur(const cv::Mat& radiance, double sigmaPx) {
    cv::Mat out;
    applyOpticsBlur(radiance, sigmaPx, out);
    return out;
}

cv::Mat applySensor(const cv::Mat& blurred, const SensorSpec& sensor, std::uint64_t noiseSeed) {
    CV_Assert(blurred.type() == CV_32F);
    const bool sixteen = sensor.bitDepth == 16;
    const double fullScale = sixteen ? 65535.0 : 255.0;
    cv::Mat out(blurred.size(), sixteen ? CV_16U : CV_8U);
    const std::vector<float>& normal = normalTable();
    const double gain = sensor.exposureGain;
    const double invWell = sensor.fullWellElectrons > 0.0 ? 1.0 / sensor.fullWellElectrons : 0.0;
    const double read = std::max(0.0, sensor.readNoiseFraction);
    const double read2 = read * read;
    const bool gammaOn = sensor.gamma > 0.0 && sensor.gamma != 1.0;
    // Response curve v^(1/gamma) tabulated finely enough to be exact at 16 bits.
    constexpr int kLut = 1 << 16;
    std::vector<float> lut;
    if (gammaOn) {
        lut.resize(kLut + 1);
        for (int i = 0; i <= kLut; ++i)
            lut[i] = static_cast<float>(std::pow(static_cast<double>(i) / kLut, 1.0 / sensor.gamma));
    }
    cv::parallel_for_(cv::Range(0, blurred.rows), [&](const cv::Range& r) {
        for (int y = r.start; y < r.end; ++y) {
            std::uint64_t state = hashKey(noiseSeed, static_cast<std::uint64_t>(y));
            auto gauss = [&] {
                state += 0x9E3779B97F4A7C15ull;
                return normal[mixHash(state) >> (64 - kNormalTableBits)];
            };
            const float* src = blurred.ptr<float>(y);
            for (int x = 0; x < blurred.cols; ++x) {
                double v = src[x] * gain;
                // Shot and read noise are independent Gaussians: one draw with their summed variance.
                const double var = std::max(v, 0.0) * invWell + read2;
                if (var > 0.0) v += std::sqrt(var) * gauss();
                v = std::clamp(v, 0.0, 1.0);
                if (gammaOn) {
                    const double f = v * kLut;
                    const int i = std::min(static_cast<int>(f), kLut - 1);
                    v = lut[i] + (f - i) * (lut[i + 1] - lut[i]);
                }
                const double q = std::floor(v * fullScale + 0.5);
                if (sixteen)
                    out.ptr<std::uint16_t>(y)[x] = static_cast<std::uint16_t>(q);
                else
                    out.ptr<std::uint8_t>(y)[x] = static_cast<std::uint8_t>(q);
            }
        }
    });
    return out;
}

Renderer::Renderer(const SceneSpec& spec) : spec_(spec) {
    for (Side s : {Side::Left, Side::Right}) cameras_[sideIndex(s)] = trueCamera(spec_, s);
}

const cv::Mat& Renderer::rayTable(Side side) {
    cv::Mat& table = rays_[sideIndex(side)];
    if (!table.empty()) return table;
    const CameraModel& cam = camera(side);
    const cv::Size size = cam.intrinsics.imageSize;
    table.create(size.height + 1, size.width + 1, CV_32FC2);
    cv::parallel_for_(cv::Range(0, table.rows), [&](const cv::Range& r) {
        for (int j = r.start; j < r.end; ++j) {
            auto* row = table.ptr<cv::Vec2f>(j);
            for (int i = 0; i < table.cols; ++i) {
                const cv::Point2d n = cam.pixelToNormalised({i - 0.5, j - 0.5});
                row[i] = cv::Vec2f(static_cast<float>(n.x), static_cast<float>(n.y));
            }
        }
    });
    return table;
}

namespace {

constexpr int kTile = 16;  // corners per tile side for culling

// Rays of a tile stay within delta (unit directions) of its centre ray; up to t_max (where they
// reach the floor) they stay within t_max * delta of it, so anything farther than that from the
// centre ray (plus its own size) cannot be hit by any of them.
TileMask tileMask(const TraceContext& c, const cv::Mat& rays, const cv::Matx33d& camToWorld, int x0, int x1,
                  int y0, int y1) {
    TileMask m;
    auto unitDir = [&](int x, int y) {
        const cv::Vec2f n = rays.at<cv::Vec2f>(y, x);
        return cv::normalize(camToWorld * cv::Vec3d(n[0], n[1], 1.0));
    };
    const cv::Vec3d dc = unitDir((x0 + x1) / 2, (y0 + y1) / 2);
    const cv::Vec3d corners[4] = {unitDir(x0, y0), unitDir(x1, y0), unitDir(x0, y1), unitDir(x1, y1)};
    double delta = 0.0, tMax = 0.0;
    for (const cv::Vec3d& d : corners) {
        if (d[2] >= -1e-6) return m;  // some rays never reach the floor: no bound
        delta = std::max(delta, cv::norm(d - dc));
        tMax = std::max(tMax, (c.floorZ - c.eye[2]) / d[2]);
    }
    if (tMax <= 0.0) return m;
    const double reach = 1.05 * tMax * (1.1 * delta + 1e-9);
    if (c.bar) {
        const cv::Vec3d n = dc.cross(c.barState.direction);
        const double nn = cv::norm(n);
        if (nn > 1e-6) {
            const double lineDist = std::abs((c.eye - c.barState.axisPointMm).dot(n)) / nn;
            m.bar = lineDist - reach <= c.barMaxRadiusMm;
        }
    }
    m.steam = 0;
    for (size_t k = 0; k < c.steam.size(); ++k) {
        const double lineDist = cv::norm((c.steam[k].centreMm - c.eye).cross(dc));
        if (lineDist - reach <= c.steam[k].radiusMm) m.steam |= 1u << k;
    }
    return m;
}

// A camera's corner-ray table cut into tiles of kTile corners, each with what its rays can hit.
// Tile (tx, ty) covers corners [kTile tx, kTile tx + kTile] (clipped): every pixel's four corners
// lie in the tile of its top-left corner.
struct TiledRays {
    const cv::Mat& rays;  // CV_32FC2, (h + 1) x (w + 1)
    cv::Matx33d camToWorld;
    int w = 0, h = 0;  // pixels
    int tilesX = 0, tilesY = 0;
    std::vector<TileMask> masks;

    TiledRays(const TraceContext& ctx, const cv::Mat& cornerRays, const cv::Matx33d& toWorld)
        : rays(cornerRays), camToWorld(toWorld), w(rays.cols - 1), h(rays.rows - 1) {
        tilesX = w / kTile + 1;
        tilesY = h / kTile + 1;
        masks.resize(static_cast<size_t>(tilesX) * tilesY);
        cv::parallel_for_(cv::Range(0, tilesY), [&](const cv::Range& r) {
            for (int ty = r.start; ty < r.end; ++ty) {
                for (int tx = 0; tx < tilesX; ++tx) {
                    masks[static_cast<size_t>(ty) * tilesX + tx] =
                        tileMask(ctx, rays, camToWorld, tx * kTile, std::min((tx + 1) * kTile, w), ty * kTile,
                                 std::min((ty + 1) * kTile, h));
                }
            }
        });
    }
    [[nodiscard]] const TileMask& maskOf(int i, int j) const {
        return masks[static_cast<size_t>(j / kTile) * tilesX + i / kTile];
    }
};

// Radiance and surface id at every pixel corner.
void traceCorners(const TraceContext& ctx, const TiledRays& t, cv::Mat& radiance, cv::Mat& ids) {
    radiance.create(t.h + 1, t.w + 1, CV_32F);
    ids.create(t.h + 1, t.w + 1, CV_32S);
    cv::parallel_for_(cv::Range(0, t.h + 1), [&](const cv::Range& r) {
        for (int j = r.start; j < r.end; ++j) {
            const auto* ray = t.rays.ptr<cv::Vec2f>(j);
            float* rad = radiance.ptr<float>(j);
            auto* id = ids.ptr<std::uint32_t>(j);
            for (int i = 0; i <= t.w; ++i) {
                const RaySample s =
                    trace(ctx, cornerDirection(t.camToWorld, ray[i][0], ray[i][1]), t.maskOf(i, j));
                rad[i] = s.radiance;
                id[i] = s.id;
            }
        }
    });
}

// n sub-pixel sample positions and the quarter of the pixel each falls in (x half + 2 y half),
// for the half-pixel grid the optics blur near sharp radiance runs on (image()).
struct SubPixelPattern {
    std::vector<cv::Point2d> at;
    std::vector<int> quarter;

    explicit SubPixelPattern(int n) : at(static_cast<size_t>(n)), quarter(static_cast<size_t>(n)) {
        for (int k = 0; k < n; ++k) at[k] = subsamplePosition(k, n);
        for (int k = 0; k < n; ++k) quarter[k] = (at[k].x >= 0.5) + 2 * (at[k].y >= 0.5);
    }
};

// The mean radiance of the pixel whose corner rays are c00 (top left), c10, c01, c11 over the
// pattern's sub-pixel rays, and the mean of each quarter (the pixel mean for an empty quarter).
// Sub-pixel rays are interpolated bilinearly in the corner table: the lens is smooth on that
// scale (error far below 1e-3 px).
float supersamplePixel(const TraceContext& ctx, const cv::Matx33d& camToWorld, const TileMask& mask,
                       const cv::Vec2d (&c)[4], const SubPixelPattern& pattern, float (&quarterMean)[4]) {
    const cv::Vec2d &c00 = c[0], &c10 = c[1], &c01 = c[2], &c11 = c[3];
    const cv::Vec2d ex = c10 - c00, ey = c01 - c00, exy = c11 - c10 - c01 + c00;
    double sum = 0.0, quarterSum[4] = {0, 0, 0, 0};
    int quarterCount[4] = {0, 0, 0, 0};
    for (size_t k = 0; k < pattern.at.size(); ++k) {
        const cv::Point2d& f = pattern.at[k];
        const cv::Vec2d q = c00 + f.x * ex + f.y * ey + (f.x * f.y) * exy;
        const double L = trace(ctx, cornerDirection(camToWorld, q[0], q[1]), mask).radiance;
        sum += L;
        quarterSum[pattern.quarter[k]] += L;
        ++quarterCount[pattern.quarter[k]];
    }
    const float mean = static_cast<float>(sum / static_cast<double>(pattern.at.size()));
    for (int q = 0; q < 4; ++q)
        quarterMean[q] = quarterCount[q] ? static_cast<float>(quarterSum[q] / quarterCount[q]) : mean;
    return mean;
}

}  // namespace

cv::Mat Renderer::radiance(Side side, const Exposure& exposure) {
    cv::Mat out;
    radianceInto(side, exposure, out);
    return out;
}

void Renderer::radianceInto(Side side, const Exposure& exposure, cv::Mat& out) {
    const CameraModel& cam = camera(side);
    TraceContext ctx = makeContext(spec_, exposure, cam.centreWorld());
    ctx.pxPerRadian = cam.intrinsics.fxPx;
    const TiledRays tiles(ctx, rayTable(side), cam.pose.R.t());
    traceCorners(ctx, tiles, cornerRadiance_, cornerId_);
    const int w = tiles.w, h = tiles.h;
    out.create(h, w, CV_32F);
    const int side1 = std::max(1, spec_.sensor.supersampling);
    const int n = side1 * side1;
    // Pixels inside the limb (all corners on the bar, darkening non-linear) need fewer samples
    // than pixels a silhouette crosses: a quarter, at least 4.
    const SubPixelPattern full(n), limb(std::min(n, std::max(4, n / 4)));
    std::atomic<std::int64_t> mixed{0};
    std::mutex mixedLock;
    mixed_.clear();
    cv::parallel_for_(cv::Range(0, h), [&](const cv::Range& r) {
        std::int64_t localMixed = 0;
        std::vector<MixedPixel> local;
        for (int j = r.start; j < r.end; ++j) {
            const auto* ray0 = tiles.rays.ptr<cv::Vec2f>(j);
            const auto* ray1 = tiles.rays.ptr<cv::Vec2f>(j + 1);
            const float* rad0 = cornerRadiance_.ptr<float>(j);
            const float* rad1 = cornerRadiance_.ptr<float>(j + 1);
            const auto* id0 = cornerId_.ptr<std::uint32_t>(j);
            const auto* id1 = cornerId_.ptr<std::uint32_t>(j + 1);
            float* dst = out.ptr<float>(j);
            for (int i = 0; i < w; ++i) {
                if (!isMixedPixel(id0[i], id0[i + 1], id1[i], id1[i + 1])) {
                    dst[i] = 0.25f * (rad0[i] + rad0[i + 1] + rad1[i] + rad1[i + 1]);
                    continue;
                }
                ++localMixed;
                const bool sameSurface = id0[i] == id0[i + 1] && id0[i] == id1[i] && id0[i] == id1[i + 1];
                const cv::Vec2d corners[4] = {ray0[i], ray0[i + 1], ray1[i], ray1[i + 1]};
                MixedPixel mp{j * w + i, {}};
                dst[i] = supersamplePixel(ctx, tiles.camToWorld, tiles.maskOf(i, j), corners,
                                          sameSurface ? limb : full, mp.quarter);
                local.push_back(mp);
            }
        }
        mixed += localMixed;
        const std::lock_guard<std::mutex> lock(mixedLock);
        mixed_.insert(mixed_.end(), local.begin(), local.end());
    });
    supersampled_ = mixed.load();
    indexMixedPixels(w, h);
}

// mixed_ in index order, and where each row's run of it starts.
void Renderer::indexMixedPixels(int w, int h) {
    std::sort(mixed_.begin(), mixed_.end(),
              [](const MixedPixel& a, const MixedPixel& b) { return a.index < b.index; });
    mixedWidth_ = w;
    mixedRowStart_.assign(static_cast<size_t>(h) + 1, 0);
    for (const MixedPixel& mp : mixed_) ++mixedRowStart_[static_cast<size_t>(mp.index / w) + 1];
    for (int j = 0; j < h; ++j)
        mixedRowStart_[static_cast<size_t>(j) + 1] += mixedRowStart_[static_cast<size_t>(j)];
}

// Physically the optics blur the continuous radiance and the pixel then integrates the blurred
// field. Blurring the pixel means with a sampled Gaussian (applyOpticsBlur) treats each pixel's
// light as if it sat at the pixel's centre: exact for radiance smooth across pixels, but not
// where a silhouette or a limb crosses a pixel. There the edge comes out where the sub-pixel
// position of the light says it should not: a 5.7-px limb-darkened bar rendered that way gives
// edges 0.06 px inside the silhouette (tests/core/test_synth_limb_pixels.cpp). Near every
// supersampled pixel the blur is therefore redone on a half-pixel grid (quarter means from the
// sub-pixel samples, bilinear quarters from the corner rays elsewhere), then averaged back over
// each pixel's four quarters: the same chain, quadrature at half the pitch (0.06 -> < 0.01 px).
void Renderer::refineBlurNearSharpRadiance(double sigmaPx, cv::Mat& blurred) const {
    if (sigmaPx <= 0.0 || mixed_.empty()) return;
    const int w = blurred.cols, h = blurred.rows;
    CV_Assert(w == mixedWidth_ && static_cast<int>(mixedRowStart_.size()) == h + 1);
    // Reach of the blur in pixels (cv::GaussianBlur's kernel radius is ~4 sigma at either pitch).
    const int reach = static_cast<int>(std::ceil(4.0 * sigmaPx)) + 1;
    constexpr int kBlock = 32;
    const int bx = (w + kBlock - 1) / kBlock, by = (h + kBlock - 1) / kBlock;
    std::vector<char> active(static_cast<size_t>(bx) * by, 0);
    for (const MixedPixel& mp : mixed_) {
        const int x = mp.index % w, y = mp.index / w;
        for (int j = std::max(0, y - reach) / kBlock; j <= std::min(h - 1, y + reach) / kBlock; ++j)
            for (int i = std::max(0, x - reach) / kBlock; i <= std::min(w - 1, x + reach) / kBlock; ++i)
                active[static_cast<size_t>(j) * bx + i] = 1;
    }
    std::vector<int> blocks;
    for (int b = 0; b < bx * by; ++b)
        if (active[static_cast<size_t>(b)]) blocks.push_back(b);
    cv::parallel_for_(cv::Range(0, static_cast<int>(blocks.size())), [&](const cv::Range& r) {
        cv::Mat cells, cellsBlurred;
        for (int b = r.start; b < r.end; ++b) {
            const cv::Rect block((blocks[b] % bx) * kBlock, (blocks[b] / bx) * kBlock, kBlock, kBlock);
            const cv::Rect out = block & cv::Rect(0, 0, w, h);
            const cv::Rect reg =
                cv::Rect(out.x - reach, out.y - reach, out.width + 2 * reach, out.height + 2 * reach) &
                cv::Rect(0, 0, w, h);
            cells.create(2 * reg.height, 2 * reg.width, CV_32F);
            for (int y = reg.y; y < reg.y + reg.height; ++y) {
                const float* c0 = cornerRadiance_.ptr<float>(y);
                const float* c1 = cornerRadiance_.ptr<float>(y + 1);
                float* q0 = cells.ptr<float>(2 * (y - reg.y));
                float* q1 = cells.ptr<float>(2 * (y - reg.y) + 1);
                const MixedPixel* m = mixed_.data() + mixedRowStart_[static_cast<size_t>(y)];
                const MixedPixel* mEnd = mixed_.data() + mixedRowStart_[static_cast<size_t>(y) + 1];
                while (m != mEnd && m->index % w < reg.x) ++m;
                for (int x = reg.x; x < reg.x + reg.width; ++x) {
                    const int cx = 2 * (x - reg.x);
                    if (m != mEnd && m->index % w == x) {
                        q0[cx] = m->quarter[0], q0[cx + 1] = m->quarter[1];
                        q1[cx] = m->quarter[2], q1[cx + 1] = m->quarter[3];
                        ++m;
                        continue;
                    }
                    // Smooth across the pixel: the bilinear interpolant of its corners, whose
                    // mean is the pixel's value.
                    const float a = c0[x], bb = c0[x + 1], c = c1[x], d = c1[x + 1];
                    q0[cx] = (9 * a + 3 * bb + 3 * c + d) / 16,
                    q0[cx + 1] = (3 * a + 9 * bb + c + 3 * d) / 16;
                    q1[cx] = (3 * a + bb + 9 * c + 3 * d) / 16,
                    q1[cx + 1] = (a + 3 * bb + 3 * c + 9 * d) / 16;
                }
            }
            cv::GaussianBlur(cells, cellsBlurred, cv::Size(0, 0), 2.0 * sigmaPx, 2.0 * sigmaPx,
                             cv::BORDER_REFLECT);
            for (int y = out.y; y < out.y + out.height; ++y) {
                const float* s0 = cellsBlurred.ptr<float>(2 * (y - reg.y));
                const float* s1 = cellsBlurred.ptr<float>(2 * (y - reg.y) + 1);
                float* dst = blurred.ptr<float>(y);
                for (int x = out.x; x < out.x + out.width; ++x) {
                    const int cx = 2 * (x - reg.x);
                    dst[x] = 0.25f * (s0[cx] + s0[cx + 1] + s1[cx] + s1[cx + 1]);
                }
            }
        }
    });
}

cv::Mat Renderer::image(Side side, const Exposure& exposure, std::uint64_t noiseKey) {
    radianceInto(side, exposure, radiance_);
    applyOpticsBlur(radiance_, spec_.sensor.blurSigmaPx, blurred_);
    refineBlurNearSharpRadiance(spec_.sensor.blurSigmaPx, blurred_);
    return applySensor(blurred_, spec_.sensor, noiseKey);
}

cv::Mat Renderer::frame(Side side, const FrameTime& when) {
    const std::uint64_t key = hashKey(spec_.seed, 0x46524D, static_cast<std::uint64_t>(sideIndex(side)),
                                      static_cast<std::uint64_t>(when.index));
    return image(side, recordingExposure(spec_, when.exposureS), key);
}

cv::Mat Renderer::boardShot(bool high, Side side) {
    const std::uint64_t key =
        hashKey(spec_.seed, 0x425244, high ? 1 : 0, static_cast<std::uint64_t>(sideIndex(side)));
    return image(side, boardExposure(trueBoardToWorld(spec_, high)), key);
}

std::vector<cv::Mat> Renderer::intrinsicShots(Side side) {
    std::vector<cv::Mat> out;
    const std::vector<Pose> poses = intrinsicBoardPoses(spec_, side);
    for (size_t k = 0; k < poses.size(); ++k) {
        const std::uint64_t key =
            hashKey(spec_.seed, 0x494E54, static_cast<std::uint64_t>(sideIndex(side)), k);
        out.push_back(image(side, boardExposure(poses[k]), key));
    }
    return out;
}

std::vector<cv::Mat> renderIntrinsicShots(const SceneSpec& spec, Side side) {
    Renderer r(spec);
    return r.intrinsicShots(side);
}

cv::Mat renderBoardShot(const SceneSpec& spec, bool high, Side side) {
    Renderer r(spec);
    return r.boardShot(high, side);
}

}  // namespace hotgauge::synth
