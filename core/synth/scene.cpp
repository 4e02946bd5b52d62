// The synthetic station's ground truth: cameras, boards, the bar's motion, steam, timing and the
// analytic silhouette (see scene.h). Everything here is a pure function of the SceneSpec.
#include "core/synth/scene.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "core/synth/geometry.h"

namespace hotgauge::synth {

namespace {

using std::numbers::pi;
constexpr double kDeg = pi / 180.0;

// Tags that keep the random streams of different purposes apart.
enum Stream : std::uint64_t {
    kJitterStream = 0x4A49,
    kGapStream = 0x474150,
    kSteamStream = 0x5354,
    kDropStream = 0x44524F50,
    kStampStream = 0x5354414D,
    kIntrinsicStream = 0x494E54,
};

// A smooth random signal in [-1, 1]: three sinusoids with random frequencies around
// 1 / period and random phases, weights summing to 1.
double smoothJitter(std::uint64_t seed, std::uint64_t channel, double timeS, double periodS) {
    const double period = std::max(periodS, 1e-3);
    double weights = 0.0, value = 0.0;
    for (std::uint64_t k = 0; k < 3; ++k) {
        const std::uint64_t h = hashKey(seed, kJitterStream, channel, k);
        const double freq = (0.6 + 0.8 * hashUnit(h)) / period;
        const double phase = 2.0 * pi * hashUnit(mixHash(h));
        const double w = 0.5 + hashUnit(mixHash(h + 1));
        value += w * std::sin(2.0 * pi * freq * timeS + phase);
        weights += w;
    }
    return value / weights;
}

double gaussianFromHash(std::uint64_t h) {
    const double u1 = std::max(hashUnit(h), 1e-300);
    const double u2 = hashUnit(mixHash(h));
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * pi * u2);
}

cv::Vec3d barDirection(const BarSpec& b) {
    return {std::sin(b.yawDeg * kDeg), std::cos(b.yawDeg * kDeg), 0.0};
}

// Horizontal unit vector across the bar.
cv::Vec3d barAcross(const BarSpec& b) { return {std::cos(b.yawDeg * kDeg), -std::sin(b.yawDeg * kDeg), 0.0}; }

cv::Matx33d rotX(double a) { return {1, 0, 0, 0, std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a)}; }
cv::Matx33d rotY(double a) { return {std::cos(a), 0, std::sin(a), 0, 1, 0, -std::sin(a), 0, std::cos(a)}; }
cv::Matx33d rotZ(double a) { return {std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0, 0, 0, 1}; }

}  // namespace

void resizeCameras(SceneSpec& spec, int widthPx, int heightPx) {
    for (SynthCameraSpec* c : {&spec.left, &spec.right}) {
        const double scale = static_cast<double>(widthPx) / c->widthPx;
        c->focalPx *= scale;
        c->principalOffsetXPx *= scale;
        c->principalOffsetYPx *= scale;
        c->widthPx = widthPx;
        c->heightPx = heightPx;
    }
}

CameraModel trueCamera(const SceneSpec& spec, Side side) {
    const SynthCameraSpec& c = side == Side::Left ? spec.left : spec.right;
    CameraModel cam;
    cam.intrinsics.fxPx = c.focalPx;
    cam.intrinsics.fyPx = c.focalPx;
    cam.intrinsics.cxPx = 0.5 * (c.widthPx - 1) + c.principalOffsetXPx;
    cam.intrinsics.cyPx = 0.5 * (c.heightPx - 1) + c.principalOffsetYPx;
    cam.intrinsics.k1 = c.k1;
    cam.intrinsics.k2 = c.k2;
    cam.intrinsics.p1 = c.p1;
    cam.intrinsics.p2 = c.p2;
    cam.intrinsics.k3 = c.k3;
    cam.intrinsics.imageSize = cv::Size(c.widthPx, c.heightPx);
    cam.pose = Pose::lookAt({c.positionXMm, c.positionYMm, c.positionZMm},
                            {c.lookAtXMm, c.lookAtYMm, c.lookAtZMm}, {0.0, 1.0, 0.0}, c.rollDeg);
    return cam;
}

Pose trueBoardToWorld(const SceneSpec& spec, bool high) {
    const BoardSpec& b = spec.board;
    const CalibrationShotSpec& cal = spec.calibration;
    const double yaw = cal.boardYawDeg * kDeg;
    // Seen from above: z into the board is world -z, so y = z cross x.
    const cv::Vec3d x(std::cos(yaw), std::sin(yaw), 0.0);
    const cv::Vec3d y(std::sin(yaw), -std::cos(yaw), 0.0);
    const cv::Vec3d z(0.0, 0.0, -1.0);
    const cv::Matx33d R(x[0], y[0], z[0], x[1], y[1], z[1], x[2], y[2], z[2]);
    const cv::Vec3d centreBoard(0.5 * (b.innerCornersX - 1) * b.squareMm,
                                0.5 * (b.innerCornersY - 1) * b.squareMm, 0.0);
    const cv::Vec3d centreWorld(cal.boardCentreXMm, cal.boardCentreYMm,
                                high ? cal.highBoardZMm : cal.lowBoardZMm);
    return Pose{R, centreWorld - R * centreBoard};
}

std::vector<Pose> intrinsicBoardPoses(const SceneSpec& spec, Side side) {
    const CameraModel cam = trueCamera(spec, side);
    const cv::Size size = cam.intrinsics.imageSize;
    const BoardSpec& b = spec.board;
    const double sq = b.squareMm, m = b.marginMm;
    const cv::Vec3d centreBoard(0.5 * (b.innerCornersX - 1) * sq, 0.5 * (b.innerCornersY - 1) * sq, 0.0);
    const double x0 = -sq - m, x1 = b.innerCornersX * sq + m;
    const double y0 = -sq - m, y1 = b.innerCornersY * sq + m;
    // The outline, sampled along its edges because distortion bows straight lines.
    std::vector<cv::Vec3d> outline;
    for (int i = 0; i <= 8; ++i) {
        const double f = i / 8.0;
        outline.emplace_back(x0 + f * (x1 - x0), y0, 0.0);
        outline.emplace_back(x0 + f * (x1 - x0), y1, 0.0);
        outline.emplace_back(x0, y0 + f * (y1 - y0), 0.0);
        outline.emplace_back(x1, y0 + f * (y1 - y0), 0.0);
    }
    const double borderPx = 6.0;
    auto fits = [&](const Pose& p) {
        for (const cv::Vec3d& q : outline) {
            const cv::Vec3d w = p.R * q + p.t;
            if (cam.pose.toCamera(w)[2] <= 0.0) return false;
            const cv::Point2d px = cam.project(w);
            if (!(px.x >= borderPx && px.y >= borderPx && px.x <= size.width - 1 - borderPx &&
                  px.y <= size.height - 1 - borderPx))
                return false;
        }
        return true;
    };
    // Where the views aim in the image (fractions of the half size): the centre, the four
    // corners, the four edges, then anywhere.
    static const double kTargets[9][2] = {{0, 0},  {-1, -1}, {1, -1}, {-1, 1}, {1, 1},
                                          {0, -1}, {0, 1},   {-1, 0}, {1, 0}};
    const cv::Matx33d camToWorld = cam.pose.R.t();
    const cv::Vec3d camX = camToWorld * cv::Vec3d(1, 0, 0);
    std::vector<Pose> poses;
    const int n = std::max(0, spec.calibration.intrinsicViews);
    for (int k = 0; k < n; ++k) {
        const std::uint64_t h =
            hashKey(spec.seed, kIntrinsicStream, static_cast<std::uint64_t>(sideIndex(side)),
                    static_cast<std::uint64_t>(k));
        auto uniform = [&](int i, double lo, double hi) { return lo + (hi - lo) * hashUnit(hashKey(h, i)); };
        const double tx = k < 9 ? kTargets[k][0] : uniform(1, -1.0, 1.0);
        const double ty = k < 9 ? kTargets[k][1] : uniform(2, -1.0, 1.0);
        const double tiltMag = (k == 0 ? 12.0 : uniform(3, 15.0, 38.0)) * kDeg;
        const double tiltDir = uniform(4, 0.0, 2.0 * pi);
        const double spin = uniform(5, -20.0, 20.0) * kDeg;
        double dist = spec.calibration.intrinsicDistanceMm * uniform(6, 0.9, 1.1);
        const cv::Matx33d tilt =
            rotZ(spin) * rotX(tiltMag * std::cos(tiltDir)) * rotY(tiltMag * std::sin(tiltDir));
        bool placed = false;
        for (int attempt = 0; attempt < 12 && !placed; ++attempt, dist *= 1.12) {
            for (double lambda = 1.0; lambda >= -1e-9 && !placed; lambda -= 0.05) {
                const cv::Point2d target(cam.intrinsics.cxPx + lambda * tx * 0.5 * size.width,
                                         cam.intrinsics.cyPx + lambda * ty * 0.5 * size.height);
                const cv::Vec3d ray = cam.rayWorld(target);
                // Face the board to its line of sight, then tilt it: obliquity stays within the tilt.
                const cv::Vec3d zb = ray;
                const cv::Vec3d xb = cv::normalize(camX - camX.dot(zb) * zb);
                const cv::Vec3d yb = zb.cross(xb);
                const cv::Matx33d facing(xb[0], yb[0], zb[0], xb[1], yb[1], zb[1], xb[2], yb[2], zb[2]);
                const cv::Matx33d R = facing * tilt;
                const cv::Vec3d centre = cam.centreWorld() + dist * ray;
                const Pose p{R, centre - R * centreBoard};
                if (fits(p)) {
                    poses.push_back(p);
                    placed = true;
                }
            }
        }
        if (!placed) {  // a board larger than the view: keep it frontal at the centre, far away
            const cv::Vec3d ray = cam.rayWorld({cam.intrinsics.cxPx, cam.intrinsics.cyPx});
            const cv::Matx33d R = camToWorld;
            poses.push_back(Pose{R, cam.centreWorld() + dist * ray - R * centreBoard});
        }
    }
    return poses;
}

BarState barStateAt(const SceneSpec& spec, double timeS) {
    const BarSpec& b = spec.bar;
    BarState st;
    st.direction = barDirection(b);
    const double lateral = b.lateralJitterMm * smoothJitter(spec.seed, 1, timeS, b.jitterPeriodS);
    const double lift = b.heightJitterMm * smoothJitter(spec.seed, 2, timeS, b.jitterPeriodS);
    st.axisPointMm =
        cv::Vec3d(b.axisXMm, b.axisYMm, b.heightMm) + lateral * barAcross(b) + cv::Vec3d(0, 0, lift);
    st.travelMm = b.speedMmPerS * timeS;
    st.taperMmPerM = b.taperMmPerM;
    // The taper belongs to the material: the section now at s was at s - travel at t = 0.
    st.diameterMm = b.diameterMm - b.taperMmPerM * 1e-3 * st.travelMm;
    if (b.headStartMm >= kEndlessHeadMm) {
        st.headMm = std::numeric_limits<double>::infinity();
        st.tailMm = -std::numeric_limits<double>::infinity();
    } else {
        st.headMm = b.headStartMm + st.travelMm;
        st.tailMm = st.headMm - b.lengthMm;
    }
    st.present = true;
    if (b.absentFraction > 0.0) {
        const double fps = spec.timing.fps > 0.0 ? spec.timing.fps : 30.0;
        const auto slot = static_cast<std::int64_t>(std::floor(timeS * fps / kGapSlotFrames + 1e-9));
        st.present =
            hashUnit(hashKey(spec.seed, kGapStream, static_cast<std::uint64_t>(slot))) >= b.absentFraction;
    }
    return st;
}

double stationAxialMm(const SceneSpec& spec, const BarState& bar) {
    const cv::Vec3d station(spec.calibration.boardCentreXMm, spec.calibration.boardCentreYMm,
                            bar.axisPointMm[2]);
    return bar.axialOf(station);
}

Truth truthAt(const SceneSpec& spec, double timeS, const CameraModel& camera) {
    const BarState bar = barStateAt(spec, timeS);
    const double s = stationAxialMm(spec, bar);
    Truth t;
    t.axisPointMm = bar.pointAt(s);
    t.diameterMm = bar.diameterAt(s);
    const cv::Point2d px = camera.project(t.axisPointMm);
    const cv::Size size = camera.intrinsics.imageSize;
    const bool inImage = px.x >= 0.0 && px.y >= 0.0 && px.x <= size.width - 1 && px.y <= size.height - 1;
    t.present = bar.present && s >= bar.tailMm && s <= bar.headMm && inImage;
    return t;
}

std::vector<SteamBlob> steamAt(const SceneSpec& spec, double timeS) {
    std::vector<SteamBlob> blobs;
    const SteamSpec& st = spec.steam;
    if (st.blobsPerFrame <= 0 || st.radiusMm <= 0.0 || st.opacity <= 0.0) return blobs;
    const BarSpec& b = spec.bar;
    const cv::Vec3d along = barDirection(b), across = barAcross(b);
    const cv::Vec3d axisPoint(b.axisXMm, b.axisYMm, b.heightMm);
    const cv::Vec3d stationPlan(spec.calibration.boardCentreXMm, spec.calibration.boardCentreYMm, b.heightMm);
    const cv::Vec3d station = axisPoint + (stationPlan - axisPoint).dot(along) * along;
    const double r = 0.5 * b.diameterMm;
    const double lifeS = 0.4;
    for (int k = 0; k < st.blobsPerFrame; ++k) {
        const std::uint64_t kk = static_cast<std::uint64_t>(k);
        const double phase = hashUnit(hashKey(spec.seed, kSteamStream, kk));
        const double cyclePos = timeS / lifeS + phase;
        const double cycle = std::floor(cyclePos);
        const double ageS = (cyclePos - cycle) * lifeS;
        const std::uint64_t h = hashKey(spec.seed, kSteamStream, kk,
                                        static_cast<std::uint64_t>(static_cast<std::int64_t>(cycle)));
        auto uniform = [&](int i, double lo, double hi) { return lo + (hi - lo) * hashUnit(hashKey(h, i)); };
        const double radius = st.radiusMm * uniform(1, 0.6, 1.4);
        // Born over one of the two edges (or the middle), rising and drifting across.
        const double side = uniform(2, -1.0, 1.0) < 0.0 ? -1.0 : 1.0;
        const double acrossMm = side * (r + radius * uniform(3, -0.8, 0.6));
        const double alongMm = uniform(4, -1200.0, 1200.0);
        const double upMm = r + radius * uniform(5, 0.2, 2.0) + 250.0 * ageS;
        const double driftMm = uniform(6, -150.0, 150.0) * ageS;
        SteamBlob blob;
        blob.radiusMm = radius;
        blob.centreMm = station + alongMm * along + (acrossMm + driftMm) * across + cv::Vec3d(0, 0, upMm);
        blobs.push_back(blob);
    }
    return blobs;
}

std::vector<FrameTime> frameSchedule(const SceneSpec& spec, Side side) {
    const TimingSpec& tm = spec.timing;
    const double period = 1.0 / (tm.fps > 0.0 ? tm.fps : 30.0);
    std::vector<FrameTime> out;
    const auto s = static_cast<std::uint64_t>(sideIndex(side));
    for (int i = 0; i < tm.frames; ++i) {
        const auto ii = static_cast<std::uint64_t>(i);
        if (tm.dropProbability > 0.0 && hashUnit(hashKey(spec.seed, kDropStream, s, ii)) < tm.dropProbability)
            continue;
        FrameTime f;
        f.index = i;
        f.exposureS = side == Side::Left
                          ? i * period
                          : tm.rightOffsetMs * 1e-3 + i * period * (1.0 + tm.rightDriftPpm * 1e-6);
        const double jitterNs =
            tm.timestampJitterUs * 1e3 * gaussianFromHash(hashKey(spec.seed, kStampStream, s, ii));
        f.monoNs = tm.startNs + static_cast<std::int64_t>(std::llround(f.exposureS * 1e9 + jitterNs));
        out.push_back(f);
    }
    return out;
}

RowSilhouette silhouetteOnRow(const CameraModel& camera, const BarState& bar, double rowPx) {
    RowSilhouette out;
    const cv::Vec3d eye = camera.centreWorld();
    auto disc = [&](double u) {
        const cv::Point2d n = camera.pixelToNormalised({u, rowPx});
        return barLineDiscriminant(eye, camera.pose.toWorldDirection({n.x, n.y, 1.0}), bar);
    };
    // Between two samples of opposite sign, bisect to the tangent ray.
    auto refine = [&](double lo, double hi, double fLo) {
        for (int it = 0; it < 60 && hi - lo > 1e-11; ++it) {
            const double mid = 0.5 * (lo + hi);
            const double fm = disc(mid);
            if ((fm > 0.0) == (fLo > 0.0)) {
                lo = mid;
                fLo = fm;
            } else {
                hi = mid;
            }
        }
        return 0.5 * (lo + hi);
    };
    const int w = camera.intrinsics.imageSize.width;
    double prevU = -0.5, prevF = disc(prevU);
    bool haveLeft = false;
    for (int i = 0; i <= w; ++i) {
        const double u = std::min(i + 0.5, w - 0.5);
        const double f = disc(u);
        if (prevF <= 0.0 && f > 0.0 && !haveLeft) {
            out.leftPx = refine(prevU, u, prevF);
            haveLeft = true;
        } else if (prevF > 0.0 && f <= 0.0 && haveLeft) {
            out.rightPx = refine(prevU, u, prevF);
            out.found = true;
        }
        prevU = u;
        prevF = f;
    }
    return out;
}

}  // namespace hotgauge::synth
