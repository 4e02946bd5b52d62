// Pair measurement: observe the bar in both cameras, fit the cylinder tangent to both cameras'
// silhouette planes (true diameter), and run the paper's registration, fusion and planar sizing.
#include "core/measure/measure.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numeric>
#include <opencv2/imgproc.hpp>
#include <ostream>

#include "core/image_util.h"
#include "core/measure/registration.h"
#include "core/measure/tangent_geometry.h"

namespace hotgauge::measure {

ReasonText& ReasonText::assign(std::string_view prefix, std::string_view rest) {
    const std::size_t a = std::min(prefix.size(), kCapacity);
    const std::size_t b = std::min(rest.size(), kCapacity - a);
    // memmove: the text may be this reason's own (r = r.view()). Not with an empty view's
    // data(), which may be null (memmove's arguments must not be, even for 0 bytes: UBSan).
    if (a) std::memmove(text_, prefix.data(), a);
    if (b) std::memmove(text_ + a, rest.data(), b);
    size_ = a + b;
    text_[size_] = '\0';
    return *this;
}

std::ostream& operator<<(std::ostream& out, const ReasonText& reason) { return out << reason.view(); }

using detail::Line2;
using detail::QrEval;

namespace {

cv::Point2d applyH(const cv::Matx33d& H, const cv::Point2d& p) {
    const cv::Vec3d v = H * cv::Vec3d(p.x, p.y, 1.0);
    return {v[0] / v[2], v[1] / v[2]};
}

Line2 fitLine2(const std::vector<cv::Point2d>& pts) {
    cv::Point2d m(0, 0);
    for (const auto& p : pts) m += p;
    m *= 1.0 / static_cast<double>(pts.size());
    double sxx = 0, syy = 0, sxy = 0;
    for (const auto& p : pts) {
        const cv::Point2d q = p - m;
        sxx += q.x * q.x, syy += q.y * q.y, sxy += q.x * q.y;
    }
    const double ang = 0.5 * std::atan2(2 * sxy, sxx - syy);
    return {m, {std::cos(ang), std::sin(ang)}};
}

double distanceToLine(const Line2& l, const cv::Point2d& p) {
    const cv::Point2d q = p - l.p;
    return std::abs(q.x * l.d[1] - q.y * l.d[0]);
}

// Both silhouette edges of one camera over the ok profiles, undistorted, into und[side].
void undistortedEdges(const CameraModel& cam, const BarObservation& obs, std::vector<cv::Point2d> und[2]) {
    for (int s = 0; s < 2; ++s) {
        und[s].clear();
        for (const BarProfile& p : obs.profiles)
            if (p.ok) und[s].push_back(undistortIdeal(cam, p.edge[s].px));
    }
}

// ---- The paper's registration quality (Algorithm 1) -------------------------------------------

using Quad = std::array<cv::Point2f, 4>;

Quad bandPolygon(const Line2 edge[2], const cv::Point2d& m, const cv::Vec2d& u, double half) {
    Quad poly;
    const double ss[2] = {-half, half};
    for (int k = 0; k < 4; ++k) {
        const int e = k < 2 ? 0 : 1;
        const double s = (k == 0 || k == 3) ? ss[0] : ss[1];
        const cv::Point2d q = edge[e].p - m;
        const double du = edge[e].d[0] * u[0] + edge[e].d[1] * u[1];
        const double t = (s - (q.x * u[0] + q.y * u[1])) / du;
        poly[static_cast<size_t>(k)] = {static_cast<float>(edge[e].p.x + t * edge[e].d[0]),
                                        static_cast<float>(edge[e].p.y + t * edge[e].d[1])};
    }
    return poly;
}

// Edge lines near the band only: the silhouette is not in the board's plane, so the right edges
// mapped by the board's homography are straight and parallel to the left ones only locally.
bool bandLines(const std::vector<cv::Point2d> pts[2], const cv::Point2d& m, const cv::Vec2d& u, double reach,
               Line2 out[2], std::vector<cv::Point2d>& near) {
    for (int s = 0; s < 2; ++s) {
        near.clear();
        for (const auto& p : pts[s]) {
            const cv::Point2d q = p - m;
            if (std::abs(q.x * u[0] + q.y * u[1]) <= reach) near.push_back(p);
        }
        if (near.size() < 3) return false;
        out[s] = fitLine2(near);
    }
    return true;
}

// leftUnd, rightUnd: the undistorted edge points of both cameras (s.leftUnd, s.rightUnd).
QrEval evalQr(const VirtualBoard& vb, const cv::Vec2d& u, const cv::Vec2d& n, double half, PairScratch& s) {
    QrEval q;
    const double reach = half + 40.0;
    for (int k = 0; k < 2; ++k) {
        s.mapped[k].clear();
        for (const auto& p : s.rightUnd[k]) s.mapped[k].push_back(applyH(vb.rightToLeft, p));
    }
    Line2 left[2], right[2];
    if (!bandLines(s.leftUnd, vb.middleLeftPx, u, reach, left, s.near) ||
        !bandLines(s.mapped, vb.middleLeftPx, u, reach, right, s.near))
        return q;
    const Quad pl = bandPolygon(left, vb.middleLeftPx, u, half);
    const Quad pr = bandPolygon(right, vb.middleLeftPx, u, half);
    // Make both convex polygons counter-clockwise, whatever order the edges came in.
    std::vector<cv::Point2f>& hl = s.hull[0];
    std::vector<cv::Point2f>& hr = s.hull[1];
    cv::convexHull(pl, hl);
    cv::convexHull(pr, hr);
    const double areaL = std::abs(cv::contourArea(hl));
    if (areaL <= 0) return q;
    const double areaI = std::abs(cv::intersectConvexConvex(hl, hr, s.overlap, true));
    auto centroid = [](const Quad& p) {
        cv::Point2d c(0, 0);
        for (const auto& x : p) c += cv::Point2d(x.x, x.y);
        return c * (1.0 / static_cast<double>(p.size()));
    };
    const cv::Point2d d = centroid(pr) - centroid(pl);
    q.offsetPx = d.x * n[0] + d.y * n[1];
    q.qr = (q.offsetPx > 0 ? 1.0 : -1.0) * 100.0 * areaI / areaL;
    q.ok = true;
    return q;
}

// ---- tangent planes ------------------------------------------------------------------------------
// The rays of one camera through both edges and the centre line of its ok profiles, into
// s.rayEdge[k][side] and s.rayMid[k]. With each edge ray, how it turns per pixel across the bar
// (s.rayTurn) and the variance of its angle across the silhouette's plane (s.rayVariance): the
// edge fit's uncertainty along the profile times that turn.
void raysOf(const CameraModel& cam, const BarObservation& obs, int k, PairScratch& s) {
    for (int side = 0; side < 2; ++side)
        s.rayEdge[k][side].clear(), s.rayTurn[k][side].clear(), s.rayVariance[k][side].clear();
    s.rayMid[k].clear();
    const cv::Point2d across(obs.normalDir[0], obs.normalDir[1]);
    for (const BarProfile& p : obs.profiles) {
        if (!p.ok) continue;
        for (int side = 0; side < 2; ++side) {
            const EdgePoint& e = p.edge[side];
            const cv::Vec3d ray = cv::normalize(cam.rayWorld(e.px));
            const cv::Vec3d turn = rayTurnPerPx(cam, e.px, ray, across);
            const double sigmaRad = e.positionSigmaPx * cv::norm(turn);
            s.rayEdge[k][side].push_back(ray);
            s.rayTurn[k][side].push_back(turn);
            s.rayVariance[k][side].push_back(std::isfinite(sigmaRad) ? sigmaRad * sigmaRad : 0.0);
        }
        s.rayMid[k].push_back(cam.rayWorld(0.5 * (p.edge[0].px + p.edge[1].px)));
    }
}

// Plane fit with rejection of rays that stray from it (a spoiled profile the 2-D checks missed).
// variances: of each ray's angle across the plane (s.planeVariance).
TangentPlane robustPlane(const cv::Vec3d& centre, const std::vector<cv::Vec3d>& rays, const cv::Vec3d& inside,
                         PairScratch& s) {
    const std::vector<double>& variances = s.planeVariance;
    TangentPlane p = fitTangentPlane(centre, rays, inside, variances);
    std::vector<double>& dev = s.deviation;
    dev.clear();
    for (const auto& d : rays) dev.push_back(std::abs(p.normal.dot(cv::normalize(d))));
    std::vector<double>& sorted = s.sortedDeviation;
    sorted.assign(dev.begin(), dev.end());
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2),
                     sorted.end());
    const double limit = std::max(4.0 * 1.4826 * sorted[sorted.size() / 2], 2e-5);
    std::vector<cv::Vec3d>& kept = s.keptRays;
    std::vector<double>& keptVariances = s.keptVariance;
    kept.clear();
    keptVariances.clear();
    for (size_t i = 0; i < rays.size(); ++i)
        if (dev[i] <= limit) kept.push_back(rays[i]), keptVariances.push_back(variances[i]);
    if (kept.size() >= 3 && kept.size() < rays.size())
        p = fitTangentPlane(centre, kept, inside, keptVariances);
    return p;
}

using PairPlanes = std::array<TangentPlane, 4>;  // both cameras, both edges

// The covariance of camera k's two planes' tilts (planes[0] and [1], fitted to its selected
// profiles' edges, the rays and turns of raysOf in `s`) through the profiles whose two edges were
// fitted together and so err together (a thin bar, BarProfile::edgeCorrelation):
// tilt_s = -A_s^-1 sum_i J_si dev_si with dev_si = g_si de_si, g_si the ray's turn across plane s
// per pixel along the profile, so
// Cov(tilt_0, tilt_1) = A_0^-1 (sum_i J_0i J_1i^T g_0i g_1i rho_i sigma_0i sigma_1i) A_1^-1.
// Zero at once when no profile's edges were fitted together (every bar but a thin one).
cv::Matx22d edgePairCovariance(const BarObservation& obs, int k, const std::vector<char>& selected,
                               const TangentPlane* planes, const PairScratch& s) {
    bool together = false;
    for (const BarProfile& p : obs.profiles) together = together || (p.ok && p.edgeCorrelation != 0.0);
    if (!together) return cv::Matx22d::zeros();
    cv::Matx22d A[2] = {cv::Matx22d::zeros(), cv::Matx22d::zeros()}, M = cv::Matx22d::zeros();
    std::size_t j = 0;
    for (const BarProfile& p : obs.profiles) {
        if (!p.ok) continue;
        const std::size_t i = j++;
        if (!selected[i]) continue;
        cv::Vec2d J[2];
        double g[2];
        for (int side = 0; side < 2; ++side) {
            const cv::Vec3d& u = s.rayEdge[k][side][i];
            J[side] = {planes[side].tilt[0].dot(u), planes[side].tilt[1].dot(u)};
            g[side] = planes[side].normal.dot(s.rayTurn[k][side][i]);
            A[side] += J[side] * J[side].t();
        }
        const double c =
            g[0] * g[1] * p.edgeCorrelation * p.edge[0].positionSigmaPx * p.edge[1].positionSigmaPx;
        if (std::isfinite(c)) M += c * (J[0] * J[1].t());
    }
    if (M == cv::Matx22d::zeros()) return M;
    return A[0].inv() * M * A[1].inv();
}

// Cylinder over a subset of the rays in `s` (selected[k][i] says whether ray i of camera k is
// used); centre[k]: camera k's centre. The planes it was fitted to into `planes`.
CylinderFit cylinderOver(const cv::Vec3d centre[2], const std::vector<char> selected[2], const cv::Vec3d& ref,
                         int minRays, PairScratch& s, PairPlanes& planes) {
    for (int k = 0; k < 2; ++k) {
        for (int side = 0; side < 2; ++side) {
            std::vector<cv::Vec3d>& rays = s.planeRays;
            rays.clear();
            s.planeVariance.clear();
            cv::Vec3d inside(0, 0, 0);
            for (size_t i = 0; i < s.rayEdge[k][side].size(); ++i)
                if (selected[k][i])
                    rays.push_back(s.rayEdge[k][side][i]),
                        s.planeVariance.push_back(s.rayVariance[k][side][i]), inside += s.rayMid[k][i];
            if (static_cast<int>(rays.size()) < minRays) return {};
            planes[static_cast<size_t>(2 * k + side)] = robustPlane(centre[k], rays, inside, s);
        }
    }
    return fitCylinderToTangentPlanes(planes, ref);
}

// Axial coordinate (along the fitted axis, from axisPoint) of a ray's closest approach.
double axialOf(const cv::Vec3d& c, const cv::Vec3d& d, const cv::Vec3d& a0, const cv::Vec3d& a) {
    const cv::Vec3d w0 = c - a0;
    const double b = d.dot(a), dd = d.dot(w0), e = a.dot(w0);
    const double den = 1.0 - b * b;
    return den > 1e-12 ? (e - b * dd) / den : e;
}

// Sorts v.
double trimmedMean(std::vector<double>& v, double trim) {
    if (v.empty()) return std::nan("");
    std::sort(v.begin(), v.end());
    const size_t cut = static_cast<size_t>(trim * static_cast<double>(v.size()));
    double s = 0;
    size_t n = 0;
    for (size_t i = cut; i + cut < v.size(); ++i) s += v[i], ++n;
    return n ? s / static_cast<double>(n) : std::nan("");
}

// The bounding box, in the frame, of the finite points of a registration map, two pixels wider and
// clipped to the frame (so that the border replicated is the frame's own); the whole frame when
// the map has no finite point. Only that neighbourhood of the band is linearised.
cv::Rect mapFootprint(const cv::Mat& map, cv::Size frame) {
    float x0 = 1e30f, y0 = 1e30f, x1 = -1e30f, y1 = -1e30f;
    for (int y = 0; y < map.rows; ++y) {
        const cv::Vec2f* r = map.ptr<cv::Vec2f>(y);
        for (int x = 0; x < map.cols; ++x)
            if (std::isfinite(r[x][0]) && std::isfinite(r[x][1]))
                x0 = std::min(x0, r[x][0]), x1 = std::max(x1, r[x][0]), y0 = std::min(y0, r[x][1]),
                y1 = std::max(y1, r[x][1]);
    }
    if (!(x0 <= x1 && y0 <= y1)) return {0, 0, frame.width, frame.height};
    const int ax = std::clamp(static_cast<int>(std::floor(x0)) - 2, 0, frame.width - 1);
    const int ay = std::clamp(static_cast<int>(std::floor(y0)) - 2, 0, frame.height - 1);
    const int bx = std::clamp(static_cast<int>(std::ceil(x1)) + 2, ax, frame.width - 1);
    const int by = std::clamp(static_cast<int>(std::ceil(y1)) + 2, ay, frame.height - 1);
    return {ax, ay, bx - ax + 1, by - ay + 1};
}

// A map's frame coordinates into a crop's starting at `corner` (what cv::subtract did, float for
// float, without its heap).
void shiftMap(cv::Mat& map, cv::Point corner) {
    const cv::Vec2f shift(static_cast<float>(corner.x), static_cast<float>(corner.y));
    for (int y = 0; y < map.rows; ++y) {
        cv::Vec2f* r = map.ptr<cv::Vec2f>(y);
        for (int x = 0; x < map.cols; ++x) r[x][0] -= shift[0], r[x][1] -= shift[1];
    }
}

}  // namespace

MeasurementEngine::MeasurementEngine(const calib::StationCalibration& calibration,
                                     const MeasureOptions& options)
    : cal_(calibration),
      opt_(options),
      boards_(calibration, options.virtualBoards, options.lambdaMin, options.lambdaMax,
              options.boardInterpolation) {
    cams_[0] = cal_.cameraModel(Side::Left);
    cams_[1] = cal_.cameraModel(Side::Right);
    poseCovariance_ = calib::stationPoseCovariance(cal_);
    stationCentre_ = measuringPoint(cal_);
    for (int k = 0; k < 2; ++k) {
        lut8_[k] = linearisationTable(CV_8U, opt_.gamma[k]);
        lut16_[k] = linearisationTable(CV_16U, opt_.gamma[k]);
        window_[k] = measuringWindow(cams_[k], stationCentre_, opt_);
    }
}

cv::Vec3d rayTurnPerPx(const CameraModel& cam, const cv::Point2d& px, const cv::Vec3d& ray,
                       const cv::Point2d& across) {
    return cv::normalize(cam.rayWorld(px + across)) - ray;
}

cv::Vec3d measuringPoint(const calib::StationCalibration& cal) {
    const double cx = 0.5 * (cal.board.innerCornersX - 1) * cal.board.squareMm;
    const double cy = 0.5 * (cal.board.innerCornersY - 1) * cal.board.squareMm;
    return cal.boardToWorld(false).toCamera({cx, cy, 0.0});
}

ProfileWindow measuringWindow(const CameraModel& cam, const cv::Vec3d& point, const MeasureOptions& options) {
    // The section projected on the low board's plane; the bar runs at some height above it in
    // an unknown direction, so the window takes the larger image scale of the two horizontal
    // directions, 25 % for the bar standing nearer the camera and 250 mm for the parallax of
    // its height along the bar.
    const cv::Point2d c = cam.project(point);
    double pxPerMm = 0.0;
    for (const cv::Vec3d& d : {cv::Vec3d(1, 0, 0), cv::Vec3d(0, 1, 0)}) {
        const cv::Point2d q = cam.project(point + 100.0 * d);
        if (std::isfinite(q.x) && std::isfinite(c.x)) pxPerMm = std::max(pxPerMm, cv::norm(q - c) / 100.0);
    }
    ProfileWindow w;
    w.centrePx = c;
    w.halfLengthPx = pxPerMm > 0 ? pxPerMm * (1.25 * options.measureHalfLengthMm + 250.0) : 0.0;
    w.minProfiles = 40;
    return w;
}

void MeasurementEngine::observeTracked(const LinearView& view, int k, TrackState& track, BarObservation& obs,
                                       ProfileScratch& scratch) const {
    BarTrack& t = track.bar[k];
    if (t.found && window_[k].halfLengthPx > 0) {
        // The stretch of the previous axis the full search would look at, widened across the bar
        // enough for the coarse search's background percentile (a tenth of the crop must be
        // background) and for the bar moving between frames.
        ProfileWindow tracked = window_[k];
        const cv::Point2d d = tracked.centrePx - t.centrePx;
        const double sw = d.x * t.axisDir[0] + d.y * t.axisDir[1];
        const cv::Point2d c = t.centrePx + cv::Point2d(sw * t.axisDir[0], sw * t.axisDir[1]);
        const double along = 1.2 * tracked.halfLengthPx + 64.0;
        const double across = 0.5 * t.widthPx + std::max(1.5 * t.widthPx, 48.0);
        const cv::Vec2d a = t.axisDir, nn(-a[1], a[0]);
        const double hx = std::abs(a[0]) * along + std::abs(nn[0]) * across;
        const double hy = std::abs(a[1]) * along + std::abs(nn[1]) * across;
        tracked.searchPx =
            cv::Rect(static_cast<int>(std::floor(c.x - hx)), static_cast<int>(std::floor(c.y - hy)),
                     static_cast<int>(std::ceil(2 * hx)), static_cast<int>(std::ceil(2 * hy)));
        observeBar(view, opt_.profiles, &tracked, obs, scratch);
        ++track.trackedSearches;
        if (obs.found) {
            t = {true, obs.centrePx, obs.axisDir, obs.widthPx};
            return;
        }
    }
    observeBar(view, opt_.profiles, &window_[k], obs, scratch);
    ++track.fullSearches;
    t = obs.found ? BarTrack{true, obs.centrePx, obs.axisDir, obs.widthPx} : BarTrack{};
}

Measurement MeasurementEngine::measure(const cv::Mat& leftFrame, const cv::Mat& rightFrame,
                                       TrackState& track) const {
    PairWork work;
    observePair(leftFrame, rightFrame, track, work);
    registerBand(leftFrame, rightFrame, track.board, work);
    fusePair(work);
    sizePair(work);
    return work.m;
}

void MeasurementEngine::linearViews(const cv::Mat& leftFrame, const cv::Mat& rightFrame, PairWork& w) const {
    // Frames are read through the linearisation tables where profiles and the band need them:
    // converting whole 2.7K frames to float cost more than everything else together.
    for (int k = 0; k < 2; ++k) {
        const cv::Mat& frame = k == 0 ? leftFrame : rightFrame;
        cv::Mat grey = frame;
        if (frame.channels() != 1) toGrey(frame, w.converted[k]), grey = w.converted[k];
        if (grey.depth() == CV_8U)
            w.view[k] = {grey, lut8_[k].data()};
        else if (grey.depth() == CV_16U)
            w.view[k] = {grey, lut16_[k].data()};
        else
            toLinearFloat(grey, opt_.gamma[k], w.converted[k]), w.view[k] = {w.converted[k], nullptr};
    }
}

namespace {

const char* cameraPrefix(int k) { return k == 0 ? "left camera: " : "right camera: "; }

// A refusal is final: the planar branch passes it through. The reasons are literals (a camera's
// prefix and its observation's reason): no formatting, no allocation.
void refuse(PairWork& w, std::string_view why, std::string_view more = {}) {
    w.m.valid = false;
    w.m.invalidReason.assign(why, more);
    w.finished = true;
}

// Why a pair's diameter is too uncertain, with its sigma: the geometry (each plane's error moves the
// radius more than kIllConditioned times as much: the across-the-bar station's is 0.5) or the edges.
void uncertainReason(Measurement& m, double limitMm) {
    constexpr double kIllConditioned = 2.0;
    char text[ReasonText::kCapacity + 1];
    std::snprintf(text, sizeof text, "%s: sigma %.3f mm > %.3f mm",
                  m.radiusSensitivity > kIllConditioned
                      ? "the cameras' geometry does not fix the size (baseline near the bar's direction?)"
                      : "the edges do not fix the diameter",
                  m.diameterSigmaMm, limitMm);
    m.invalidReason = text;
}

}  // namespace

// A thin silhouette is fitted whole (both edges, one blur shared by the bar's profiles), but below
// a few pixels width and blur trade off and noise biases the edges outwards or inwards, which no
// later check sees. Measured across the fitted edges, median over the clean profiles; -1 for none.
int MeasurementEngine::tooThinCamera(PairScratch& sc) const {
    for (int k = 0; k < 2; ++k) {
        std::vector<double>& widths = sc.values;
        widths.clear();
        for (const BarProfile& p : sc.obs[k].profiles)
            if (p.ok) widths.push_back(cv::norm(p.edge[1].px - p.edge[0].px));
        std::nth_element(widths.begin(), widths.begin() + static_cast<std::ptrdiff_t>(widths.size() / 2),
                         widths.end());
        if (!widths.empty() && widths[widths.size() / 2] < opt_.minBarWidthPx) return k;
    }
    return -1;
}

void MeasurementEngine::observePair(const cv::Mat& leftFrame, const cv::Mat& rightFrame, TrackState& track,
                                    PairWork& w) const {
    w.finished = false;
    w.haveBand = false;
    w.m = Measurement{};
    linearViews(leftFrame, rightFrame, w);
    PairScratch& sc = w.scratch;
    BarObservation* obs = sc.obs;
    for (int k = 0; k < 2; ++k) observeTracked(w.view[k], k, track, obs[k], sc.profiles);
    if (!obs[0].found && !obs[1].found) return refuse(w, obs[0].why);
    w.m.barPresent = true;
    for (int k = 0; k < 2; ++k)
        if (!obs[k].found) return refuse(w, cameraPrefix(k), obs[k].why);
    if (const int k = tooThinCamera(sc); k >= 0)
        return refuse(w, cameraPrefix(k), "the bar is too thin in the image to size");
    if (!fitTrueDiameter(w)) return;
    Measurement& m = w.m;
    if (!(m.diameterSigmaMm <= opt_.maxDiameterSigmaMm))
        uncertainReason(m, opt_.maxDiameterSigmaMm);
    else if (m.residualMm > opt_.maxResidualMm)
        m.invalidReason = "the two cameras' silhouettes disagree";
    else
        m.valid = true;
    if (!planarEnabled()) {
        m.diameterPlanarMm = m.qr = m.lambda = m.registrationHeightMm = std::nan("");
        w.finished = true;
    }
}

// Selects each camera's profiles within the measuring half length of the section (sc.selected,
// their axial positions in sc.axial) by the first cylinder's axis; "" or why the pair is refused.
std::string_view MeasurementEngine::selectSectionProfiles(const cv::Vec3d centres[2],
                                                          const CylinderFit& first, PairScratch& sc,
                                                          int& used, int& camera) const {
    const double sStation = (stationCentre_ - first.axisPoint).dot(first.axisDirection);
    used = 0;
    for (int k = 0; k < 2; ++k) {
        camera = k;
        int n = 0;
        double sLo = 1e300, sHi = -1e300;
        for (size_t i = 0; i < sc.rayMid[k].size(); ++i) {
            const double s =
                axialOf(centres[k], sc.rayMid[k][i], first.axisPoint, first.axisDirection) - sStation;
            sc.axial[k].push_back(s);
            sc.selected[k][i] = std::abs(s) <= opt_.measureHalfLengthMm;
            n += sc.selected[k][i];
            if (sc.selected[k][i]) sLo = std::min(sLo, s), sHi = std::max(sHi, s);
        }
        if (n < opt_.minProfilesPerCamera) return "too few clean profiles at the measuring section";
        // The tangent planes are fitted to the profiled stretch: where the section lies at or
        // beyond an end of it (the head just past the section), the planes are extrapolated and
        // small systematic trends of the edges along the bar grow with the overhang. Measured on
        // the default station with no head at all, profiles cut at s_max past the section:
        // s_max -100 mm 0.35 mm RMS (0.53 max), +10 mm 0.17 (0.24), +100 mm 0.06 (0.11), +200 mm
        // 0.06 (0.12), both sides (+400) 0.03 (0.05). So the profiles must reach a quarter of the
        // window past the section on both sides (docs/accuracy.md, head entering).
        const double bracket = opt_.minBracketFraction * opt_.measureHalfLengthMm;
        if (sLo > -bracket || sHi < bracket)
            return "the profiles do not reach past the measuring section on both sides";
        used += n;
    }
    return {};
}

bool MeasurementEngine::fitTrueDiameter(PairWork& w) const {
    PairScratch& sc = w.scratch;
    const cv::Vec3d centres[2] = {cams_[0].centreWorld(), cams_[1].centreWorld()};
    for (int k = 0; k < 2; ++k) {
        raysOf(cams_[k], sc.obs[k], k, sc);
        sc.selected[k].assign(sc.rayMid[k].size(), 1);
        sc.axial[k].clear();
    }
    const int minRays = std::max(3, opt_.minProfilesPerCamera / 2);
    PairPlanes planes;
    const CylinderFit first = cylinderOver(centres, sc.selected, stationCentre_, minRays, sc, planes);
    if (!first.ok) return refuse(w, "the silhouettes give no consistent cylinder"), false;
    int used = 0, camera = 0;
    if (const std::string_view why = selectSectionProfiles(centres, first, sc, used, camera); !why.empty())
        return refuse(w, cameraPrefix(camera), why), false;
    const CylinderFit fit = cylinderOver(centres, sc.selected, stationCentre_, minRays, sc, planes);
    if (!fit.ok) return refuse(w, "the silhouettes give no consistent cylinder"), false;
    Measurement& m = w.m;
    m.profiles = used;
    m.diameterMm = 2.0 * fit.radiusMm;
    m.heightMm = axisHeightAt(fit, stationCentre_) + cal_.plantDatumMm();
    m.residualMm = fit.residualMm;
    m.radiusSensitivity = fit.radiusSensitivity;
    // What this pair's edges leave uncertain, and what the calibration does (the same at every pair
    // with the bar in this place): independent, so their variances add.
    const TiltCrossCovariance pairs[2] = {
        {0, 1, edgePairCovariance(sc.obs[0], 0, sc.selected[0], &planes[0], sc)},
        {2, 3, edgePairCovariance(sc.obs[1], 1, sc.selected[1], &planes[2], sc)}};
    const PairSigma sigma = pairSigma(planes, pairs, poseCovariance_, stationCentre_);
    m.diameterSigmaMm = 2.0 * sigma.total.radiusMm;
    m.heightSigmaMm = sigma.total.heightMm;
    m.spreadMm = subSectionSpread(centres, sc);
    return true;
}

// Standard deviation of the diameters of the cylinders fitted to sub-sections of the selected
// profiles; 0 with fewer than two.
double MeasurementEngine::subSectionSpread(const cv::Vec3d centres[2], PairScratch& sc) const {
    if (opt_.segments <= 1) return 0.0;
    std::vector<double>& ds = sc.values;
    ds.clear();
    const double segMm = 2.0 * opt_.measureHalfLengthMm / opt_.segments;
    for (int g = 0; g < opt_.segments; ++g) {
        for (int k = 0; k < 2; ++k) {
            sc.subset[k].assign(sc.selected[k].size(), 0);
            for (size_t i = 0; i < sc.selected[k].size(); ++i) {
                const double s = sc.axial[k][i] + opt_.measureHalfLengthMm;
                sc.subset[k][i] = sc.selected[k][i] && s >= g * segMm && s < (g + 1) * segMm;
            }
        }
        PairPlanes planes;
        const CylinderFit f = cylinderOver(centres, sc.subset, stationCentre_, 3, sc, planes);
        if (f.ok) ds.push_back(2.0 * f.radiusMm);
    }
    if (ds.size() < 2) return 0.0;
    const double mean = std::accumulate(ds.begin(), ds.end(), 0.0) / static_cast<double>(ds.size());
    double v = 0;
    for (double d : ds) v += (d - mean) * (d - mean);
    return std::sqrt(v / static_cast<double>(ds.size() - 1));
}

// ---- The paper's method: adaptive board search on Q_R, fusion, planar sizing -----------------------
void MeasurementEngine::registerBand(const cv::Mat& leftFrame, const cv::Mat& rightFrame, BoardTrack& track,
                                     PairWork& w) const {
    if (w.finished) return;
    PairScratch& sc = w.scratch;
    Measurement& m = w.m;
    undistortedEdges(cams_[0], sc.obs[0], sc.leftUnd);
    undistortedEdges(cams_[1], sc.obs[1], sc.rightUnd);
    Line2 leftLines[2];
    for (int s = 0; s < 2; ++s) leftLines[s] = fitLine2(sc.leftUnd[s]);
    const cv::Vec2d u = leftLines[0].d;
    cv::Vec2d n(-u[1], u[0]);
    // Orient n so that a positive Q_R asks for a higher board (the paper's convention).
    {
        const QrEval lo = evalQr(boards_[0], u, n, opt_.testBandHalfPx, sc);
        const QrEval hi = evalQr(boards_[boards_.size() - 1], u, n, opt_.testBandHalfPx, sc);
        if (lo.ok && hi.ok && hi.offsetPx > lo.offsetPx) n = -n;
    }
    // The registration only serves the planar diameter: when it fails the pair keeps its validity
    // (the tangent planes do not use it) and the planar diameter is NaN.
    m.diameterPlanarMm = std::nan("");
    QrEval qbest;
    if (!searchBoard(u, n, track, sc, qbest)) {
        m.qr = qbest.ok ? qbest.qr : 0.0;
        return;
    }
    const VirtualBoard& best = sc.board;
    m.lambda = best.lambda;
    m.qr = qbest.qr;
    m.registrationHeightMm = best.heightMm + cal_.plantDatumMm();
    track.haveLambda = true;
    track.lambda = best.lambda;
    if (std::abs(m.qr) < opt_.minAbsQr) return;
    linearViews(leftFrame, rightFrame, w);
    resampleBand(leftLines, u, n, best, w);
}

// Algorithm 1's adaptive search over the cached boards from the previous pair's, then regula falsi
// on the signed offset between the two that bracket the bar; the board into sc.board. False when
// the bar is not inside the test band or outside the boards' height range (m.qr as far as known).
bool MeasurementEngine::searchBoard(const cv::Vec2d& u, const cv::Vec2d& n, const BoardTrack& track,
                                    PairScratch& sc, QrEval& qbest) const {
    auto qrAt = [&](const VirtualBoard& vb) { return evalQr(vb, u, n, opt_.testBandHalfPx, sc); };
    const int nb = boards_.size();
    int i = track.haveLambda ? static_cast<int>(std::lround((track.lambda - opt_.lambdaMin) /
                                                            (opt_.lambdaMax - opt_.lambdaMin) * (nb - 1)))
                             : nb / 2;
    i = std::clamp(i, 0, nb - 1);
    QrEval qi = qrAt(boards_[i]);
    int j = -1;
    QrEval qj;
    for (int iter = 0; iter < 2 * nb && qi.ok; ++iter) {
        const int step =
            std::max(1, static_cast<int>(std::ceil((100.0 - std::abs(qi.qr)) / opt_.qrStepDivisor)));
        const int next = std::clamp(i + (qi.qr > 0 ? step : -step), 0, nb - 1);
        if (next == i) break;  // at the end of the boards and still asking to go on
        const QrEval qn = qrAt(boards_[next]);
        if (!qn.ok) break;
        if ((qn.offsetPx > 0) != (qi.offsetPx > 0)) {
            j = next;
            qj = qn;
            break;
        }
        i = next;
        qi = qn;
    }
    if (!qi.ok || j < 0) {
        qbest = qi;
        return false;
    }
    double la = boards_.lambdaOf(i), lb = boards_.lambdaOf(j), fa = qi.offsetPx, fb = qj.offsetPx;
    VirtualBoard& best = sc.board;
    boards_.interpolate(la, best);
    qbest = qi;
    for (int it = 0; it < 8; ++it) {
        const double lm = la - fa * (lb - la) / (fb - fa);
        boards_.interpolate(lm, best);
        qbest = qrAt(best);
        if (!qbest.ok) break;
        if (std::abs(qbest.offsetPx) < 1e-4) break;
        if ((qbest.offsetPx > 0) == (fa > 0))
            la = lm, fa = qbest.offsetPx;
        else
            lb = lm, fb = qbest.offsetPx;
    }
    return true;
}

// The fused band around the board's middle point, rectified along the left bar axis: both cameras
// resampled into w.band (left, and right registered onto it by the board's homography).
void MeasurementEngine::resampleBand(const Line2 leftLines[2], const cv::Vec2d& u, const cv::Vec2d& n,
                                     const VirtualBoard& best, PairWork& w) const {
    const cv::Point2d across = leftLines[1].p - leftLines[0].p;
    const double widthPx = std::abs(across.x * n[0] + across.y * n[1]);
    const int bandW = opt_.bandLengthPx;
    // A few rows more so that the fusion's transform sizes have small prime factors (236 =
    // 4 x 59 took 3 ms per pair in the DFTs alone); 2 bandH smooth keeps bandH smooth too.
    int bandH = static_cast<int>(
        std::ceil(2.0 * profileHalfLengthPx(widthPx, opt_.profiles) + 2.0 * opt_.bandMarginPx));
    while (cv::getOptimalDFTSize(2 * bandH) != 2 * bandH) ++bandH;
    const cv::Point2d mid = 0.5 * (leftLines[0].p + leftLines[1].p);
    const cv::Point2d mq = best.middleLeftPx - mid;
    const double along = mq.x * u[0] + mq.y * u[1];
    const cv::Point2d centre = mid + cv::Point2d(along * u[0], along * u[1]);
    const cv::Point2d origin = centre - cv::Point2d(0.5 * bandW * u[0] + 0.5 * bandH * n[0],
                                                    0.5 * bandW * u[1] + 0.5 * bandH * n[1]);
    // The band's images are views of PairWork's storage, grown to the largest band seen: the
    // band's height follows the bar's width and the linearised crop moves with the bar.
    const cv::Size bandSize(bandW, bandH);
    cv::Mat maps[2] = {sizedView(w.map[0], bandSize, CV_32FC2), sizedView(w.map[1], bandSize, CV_32FC2)};
    registrationMaps(cams_[0], cams_[1], best.rightToLeft, RegistrationGrid{origin, u, n, true}, bandSize,
                     &maps[0], maps[1]);
    for (int k = 0; k < 2; ++k) {
        const cv::Rect roi = mapFootprint(maps[k], w.view[k].image.size());
        cv::Mat lin = sizedView(w.lin, roi.size(), CV_32F);
        linearRoi(w.view[k], roi, lin);
        shiftMap(maps[k], roi.tl());
        w.band[k] = sizedView(w.bandStorage[k], bandSize, CV_32F);
        remapLinearReplicate(lin, maps[k], w.band[k]);  // cv::remap, bilinear, border replicated
    }
    w.origin = origin;
    w.u = u;
    w.n = n;
    w.leftToBoardMm = best.leftToBoardMm;
    w.haveBand = true;
}

void MeasurementEngine::fusePair(PairWork& w) const {
    if (w.finished || !w.haveBand) return;
    const cv::Size size = w.band[0].size();
    if (!w.fuser || w.fuser->size() != size) {
        // One FFTW thread: the daemon gives the fusion a thread of its own and measure() runs on
        // the caller's. Estimated plans: FFTW's measured ones are chosen by timing, so two
        // fusers of one size could round differently, and the daemon must give what measure()
        // gives, bit for bit; for a band of ~384 x 100 they plan in well under a millisecond.
        fusion::FftFusionOptions fo;
        fo.threads = 1;
        fo.effort = fusion::FftPlanEffort::Estimate;
        w.fuser = std::make_unique<fusion::FftFuser>(size, fo);
    }
    // The sizes and types are the fuser's own (set just above), so an error here is a bug.
    w.fused = sizedView(w.fusedStorage, size, CV_32F);
    const std::string err = w.fuser->fuse(w.band[0], w.band[1], w.fused);
    CV_Assert(err.empty());
}

void MeasurementEngine::sizePair(PairWork& w) const {
    if (w.finished) return;
    w.finished = true;
    Measurement& m = w.m;
    const cv::Point2d origin = w.origin;
    const cv::Vec2d u = w.u, n = w.n;
    ProfileOptions po = opt_.profiles;
    po.coarseScale = 1;
    po.endMarginWidths = 0.0;
    BarObservation& fo = w.scratch.fusedObs;
    if (w.haveBand)
        observeBar(LinearView{w.fused, nullptr}, po, nullptr, fo, w.scratch.profiles);
    else
        fo = BarObservation{};
    if (fo.found && opt_.edgeMap) {
        // The paper's edge step: the forest sees the fused band (in [0, 1], what it was trained
        // on); the fitted edges only say where along each profile to look for the map's peak.
        cv::max(w.fused, 0.0, w.unitBand);
        cv::min(w.unitBand, 1.0, w.unitBand);
        opt_.edgeMap->edgeMap(w.unitBand, w.strength);
        relocateEdgesOnMap(fo, w.strength, opt_.edgeMapSearchPx);
    }
    if (fo.found) {
        std::vector<cv::Point2d>* mm = w.scratch.planarMm;
        for (int s = 0; s < 2; ++s) mm[s].clear();
        for (const BarProfile& p : fo.profiles) {
            if (!p.ok) continue;
            for (int s = 0; s < 2; ++s) {
                const cv::Point2d q = origin + cv::Point2d(p.edge[s].px.x * u[0] + p.edge[s].px.y * n[0],
                                                           p.edge[s].px.x * u[1] + p.edge[s].px.y * n[1]);
                mm[s].push_back(applyH(w.leftToBoardMm, q));
            }
        }
        if (mm[0].size() >= 3) {
            const Line2 l0 = fitLine2(mm[0]), l1 = fitLine2(mm[1]);
            std::vector<double>& ds = w.scratch.values;
            ds.clear();
            for (size_t k = 0; k < mm[0].size(); ++k)
                ds.push_back(0.5 * (distanceToLine(l1, mm[0][k]) + distanceToLine(l0, mm[1][k])));
            m.diameterPlanarMm = trimmedMean(ds, opt_.trimFraction);
        }
    }
}

}  // namespace hotgauge::measure
