// Coarse bar detection (threshold, largest blob, principal axis) and model-fitted edge profiles.
#include "core/measure/bar_profiles.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <type_traits>

#include "core/image_util.h"

namespace hotgauge::measure {

namespace {

// Reads a pixel as linear radiance: float frames directly, integer frames through the table.
template <typename T>
struct PixelReader {
    const float* lut;
    float operator()(T v) const { return lut[v]; }
};
template <>
struct PixelReader<float> {
    const float* lut;
    float operator()(float v) const { return v; }
};

// A sample interpolated from a clipped pixel is itself censored (returned at the clip value or
// above): blended with its unclipped neighbours it would look like a valid reading below the clip
// and pull the fitted edge outwards on a saturated bar (measured: +0.13 px per edge at gain 1.5).
// Its floor (what it vouches for) is the blend with the clipped pixels at the clip level: a noisy
// pixel that clipped next to one that did not says less than a sample wholly clipped, and taking
// the clip level for it pushed the edges outwards by 0.003 px each (noise 1 %, gain 1.5,
// edge-level simulation).
template <typename T>
float sampleBilinear(const cv::Mat& img, const PixelReader<T>& rd, double x, double y, float clipLevel,
                     float& floor) {
    const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
    if (x0 < 0 || y0 < 0 || x0 + 1 >= img.cols || y0 + 1 >= img.rows) return std::nanf("");
    const float fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
    const T* p0 = img.ptr<T>(y0) + x0;
    const T* p1 = img.ptr<T>(y0 + 1) + x0;
    const float r0[2] = {rd(p0[0]), rd(p0[1])}, r1[2] = {rd(p1[0]), rd(p1[1])};
    constexpr float kNoWeight = 1e-4f;  // samples on a pixel column have fx ~ 0 or ~ 1
    float top = -1.0f;
    if ((1 - fy) * (1 - fx) > kNoWeight) top = std::max(top, r0[0]);
    if ((1 - fy) * fx > kNoWeight) top = std::max(top, r0[1]);
    if (fy * (1 - fx) > kNoWeight) top = std::max(top, r1[0]);
    if (fy * fx > kNoWeight) top = std::max(top, r1[1]);
    floor = clipLevel;
    if (top < clipLevel)
        return (1 - fy) * ((1 - fx) * r0[0] + fx * r0[1]) + fy * ((1 - fx) * r1[0] + fx * r1[1]);
    auto held = [clipLevel](float v) { return std::min(v, clipLevel); };
    floor = (1 - fy) * ((1 - fx) * held(r0[0]) + fx * held(r0[1])) +
            fy * ((1 - fx) * held(r1[0]) + fx * held(r1[1]));
    return top;
}

// Percentile of an integer image by histogram, as a linear value (the table is monotonic, so the
// k-th smallest raw value maps to the k-th smallest linear one).
template <typename T>
void percentilesRaw(const cv::Mat& img, const float* lut, const double* q, double* out, int nq,
                    std::vector<int>& hist) {
    hist.assign(sizeof(T) == 1 ? 256 : 65536, 0);
    for (int y = 0; y < img.rows; ++y) {
        const T* r = img.ptr<T>(y);
        for (int x = 0; x < img.cols; ++x) ++hist[r[x]];
    }
    const size_t total = img.total();
    for (int iq = 0; iq < nq; ++iq) {
        const size_t k = std::min(total - 1, static_cast<size_t>(q[iq] * static_cast<double>(total)));
        size_t acc = 0, v = 0;
        for (; v + 1 < hist.size(); ++v) {
            acc += static_cast<size_t>(hist[v]);
            if (acc > k) break;
        }
        out[iq] = lut[v];
    }
}

double percentile(const cv::Mat& img, double q, std::vector<float>& v) {
    v.assign(img.begin<float>(), img.end<float>());
    const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size())));
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
    return v[k];
}

// The median of `values`, through `v` (a copy: nth_element reorders).
double median(const std::vector<double>& values, std::vector<double>& v) {
    v.assign(values.begin(), values.end());
    if (v.empty()) return 0;
    const size_t k = v.size() / 2;
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
    return v[k];
}

// Quadratic t(s) through the edge offsets of the profiles (t = offset along the normal) with
// rounds of rejection: the edges of a straight bar are straight in the image up to lens
// distortion (a gentle curve). Clears `ok` of the profiles off the curve.
void rejectOffCurve(std::vector<BarProfile>& profiles, const std::vector<double>& t, double maxDev,
                    ProfileScratch& scratch) {
    auto at = [](const cv::Vec3d& c, double s) { return c[0] + c[1] * s + c[2] * s * s; };
    for (int round = 0; round < 3; ++round) {
        cv::Matx33d A = cv::Matx33d::zeros();
        cv::Vec3d b(0, 0, 0);
        int n = 0;
        for (size_t i = 0; i < profiles.size(); ++i) {
            if (!profiles[i].ok) continue;
            const double s = profiles[i].alongPx * 1e-3;
            const cv::Vec3d g(1, s, s * s);
            A += g * g.t();
            b += g * t[i];
            ++n;
        }
        if (n < 4) return;
        const cv::Vec3d c = A.solve(b, cv::DECOMP_SVD);
        std::vector<double>& dev = scratch.deviations;
        dev.clear();
        for (size_t i = 0; i < profiles.size(); ++i)
            if (profiles[i].ok) dev.push_back(std::abs(t[i] - at(c, profiles[i].alongPx * 1e-3)));
        // Early rounds keep a robust margin so a cluster of spoiled profiles cannot drag the curve.
        const double limit =
            round < 2 ? std::max(maxDev, 4.0 * 1.4826 * median(dev, scratch.medianCopy)) : maxDev;
        for (size_t i = 0; i < profiles.size(); ++i)
            if (profiles[i].ok && std::abs(t[i] - at(c, profiles[i].alongPx * 1e-3)) > limit)
                profiles[i].ok = false;
    }
}

}  // namespace

double profileHalfLengthPx(double widthPx, const ProfileOptions& opt) {
    // The blob's width is an estimate (area / length): keep 10 % of slack beyond it.
    return 0.55 * widthPx + opt.outsidePx + 6.0;
}

void toLinearFloat(const cv::Mat& frame, double gamma, cv::Mat& out) {
    cv::Mat grey;
    toGrey(frame, grey);
    const double scale = grey.depth() == CV_16U ? 1.0 / 65535.0 : grey.depth() == CV_8U ? 1.0 / 255.0 : 1.0;
    grey.convertTo(out, CV_32F, scale);
    if (gamma != 1.0) cv::pow(out, gamma, out);
}

std::vector<float> linearisationTable(int depth, double gamma) {
    CV_Assert(depth == CV_8U || depth == CV_16U);
    const int n = depth == CV_8U ? 256 : 65536;
    const double scale = 1.0 / (n - 1);
    std::vector<float> t(static_cast<size_t>(n));
    for (int i = 0; i < n; ++i) {
        const float v = static_cast<float>(i * scale);
        t[static_cast<size_t>(i)] = gamma != 1.0 ? static_cast<float>(std::pow(v, gamma)) : v;
    }
    return t;
}

void linearRoi(const LinearView& view, const cv::Rect& roi, cv::Mat& out) {
    const cv::Mat src = view.image(roi);
    if (src.depth() == CV_32F) {
        src.copyTo(out);
        return;
    }
    out.create(src.size(), CV_32F);
    for (int y = 0; y < src.rows; ++y) {
        float* o = out.ptr<float>(y);
        if (src.depth() == CV_8U) {
            const uchar* r = src.ptr<uchar>(y);
            for (int x = 0; x < src.cols; ++x) o[x] = view.lut[r[x]];
        } else {
            const ushort* r = src.ptr<ushort>(y);
            for (int x = 0; x < src.cols; ++x) o[x] = view.lut[r[x]];
        }
    }
}

namespace {

// Union-find over provisional labels with parents[i] <= i (a root is its own parent and the
// smallest label of its set), as OpenCV's labelling keeps it.
int findRoot(const std::vector<int>& parents, int i) {
    while (parents[static_cast<size_t>(i)] < i) i = parents[static_cast<size_t>(i)];
    return i;
}
void setRoot(std::vector<int>& parents, int i, int root) {
    while (parents[static_cast<size_t>(i)] < i) {
        const int j = parents[static_cast<size_t>(i)];
        parents[static_cast<size_t>(i)] = root;
        i = j;
    }
    parents[static_cast<size_t>(i)] = root;
}
int unite(std::vector<int>& parents, int i, int j) {
    int root = findRoot(parents, i);
    if (i != j) root = std::min(root, findRoot(parents, j)), setRoot(parents, j, root);
    setRoot(parents, i, root);
    return root;
}

}  // namespace

Blob largestBlob(const cv::Mat& mask, cv::Mat& labels, std::vector<int>& parents, std::vector<Blob>& blobs) {
    CV_Assert(mask.type() == CV_8U);
    labels.create(mask.size(), CV_32S);
    // Pass 1: provisional labels, joined through the already scanned neighbours (left, and the
    // three above).
    parents.clear();
    parents.push_back(0);
    for (int y = 0; y < mask.rows; ++y) {
        const uchar* m = mask.ptr<uchar>(y);
        int* l = labels.ptr<int>(y);
        const int* up = y > 0 ? labels.ptr<int>(y - 1) : nullptr;
        for (int x = 0; x < mask.cols; ++x) {
            if (!m[x]) {
                l[x] = 0;
                continue;
            }
            int label = 0;
            auto join = [&](int other) {
                if (other) label = label ? unite(parents, label, other) : other;
            };
            if (x > 0) join(l[x - 1]);
            if (up) {
                if (x > 0) join(up[x - 1]);
                join(up[x]);
                if (x + 1 < mask.cols) join(up[x + 1]);
            }
            if (!label) label = static_cast<int>(parents.size()), parents.push_back(label);
            l[x] = label;
        }
    }
    // Pass 2: final labels 1.. in the order of the roots (the sets' first pixels in raster order).
    int count = 1;
    for (size_t i = 1; i < parents.size(); ++i)
        parents[i] = parents[i] < static_cast<int>(i) ? parents[static_cast<size_t>(parents[i])] : count++;
    // Pass 3: relabel, with each blob's area and bounding box.
    blobs.assign(static_cast<size_t>(count), Blob{});
    for (int y = 0; y < mask.rows; ++y) {
        int* l = labels.ptr<int>(y);
        for (int x = 0; x < mask.cols; ++x) {
            if (!l[x]) continue;
            const int label = parents[static_cast<size_t>(l[x])];
            l[x] = label;
            Blob& b = blobs[static_cast<size_t>(label)];
            // While scanning, box holds x0, y0, x1, y1 (inclusive); rows come in order.
            if (b.area++ == 0) b.box = cv::Rect(x, y, x, y);
            b.box.x = std::min(b.box.x, x), b.box.width = std::max(b.box.width, x), b.box.height = y;
        }
    }
    Blob best;
    for (int i = 1; i < count; ++i) {
        Blob b = blobs[static_cast<size_t>(i)];
        if (b.area <= best.area) continue;
        b.label = i;
        b.box = cv::Rect(b.box.x, b.box.y, b.box.width - b.box.x + 1, b.box.height - b.box.y + 1);
        best = b;
    }
    return best;
}

namespace {

// obs emptied for a new image, keeping its profiles' capacity.
void resetObservation(BarObservation& obs) {
    std::vector<BarProfile> kept = std::move(obs.profiles);
    kept.clear();
    obs = BarObservation{};
    obs.profiles = std::move(kept);
}

// The coarse search looks only around the window (aligned to the coarse grid) when the window is
// small against the frame: resizing, labelling and scanning the whole 2.7K frame cost more than
// the profiles. The crop reaches a bar width beyond the window's ends so blob ends at the crop's
// border do not eat into the window (end margin).
cv::Rect searchCrop(const cv::Mat& image, const ProfileOptions& opt, const ProfileWindow* window, int sc) {
    cv::Rect crop(0, 0, image.cols, image.rows);
    if (!window || window->halfLengthPx <= 0 || !opt.searchAroundWindow) return crop;
    const double r = 1.2 * window->halfLengthPx + 64.0;
    cv::Rect2d want(window->centrePx.x - r, window->centrePx.y - r, 2 * r, 2 * r);
    if (!window->searchPx.empty()) want = cv::Rect2d(window->searchPx);
    const int x0 = std::max(0, static_cast<int>(std::floor(want.x / sc)) * sc);
    const int y0 = std::max(0, static_cast<int>(std::floor(want.y / sc)) * sc);
    const int x1 = std::min(image.cols, static_cast<int>(std::ceil(want.x + want.width)));
    const int y1 = std::min(image.rows, static_cast<int>(std::ceil(want.y + want.height)));
    if (x1 - x0 >= 8 * sc && y1 - y0 >= 8 * sc)
        crop = cv::Rect(x0, y0, (x1 - x0) / sc * sc, (y1 - y0) / sc * sc);
    return crop;
}

// The searched crop reduced by the coarse scale into `coarse` (linear), with the background and bar
// levels into obs.
template <typename T>
void coarseImage(const LinearView& view, const cv::Mat& searched, const ProfileOptions& opt,
                 ProfileScratch& scratch, cv::Mat& coarse, BarObservation& obs) {
    const cv::Size coarseSize = coarse.size();
    if constexpr (std::is_same_v<T, float>) {
        cv::resize(searched, coarse, coarseSize, 0, 0, cv::INTER_AREA);
        // A low percentile: in a band cut around the bar, the bar covers most of the pixels.
        obs.backgroundLevel = percentile(coarse, 0.1, scratch.sorted);
        // The bar's level from the brightest fraction of the image a bar of the smallest accepted
        // area still fills: a thin bar (20 mm is 8 px of 2704) covers only ~0.3 % of the frame, and a
        // higher fraction would take the floor's glow next to it for the bar (docs/physics.md,
        // "Glow on the floor").
        obs.barLevel = percentile(coarse, 1.0 - 0.25 * opt.minAreaFraction, scratch.sorted);
    } else {
        // The coarse search on the raw frame (the averaged raw value read through the table: with
        // a gamma curve a slightly different mean, which only moves the detection threshold).
        const PixelReader<T> rd{view.lut};
        cv::Mat raw = sizedView(scratch.raw, coarseSize, searched.type());
        cv::resize(searched, raw, coarseSize, 0, 0, cv::INTER_AREA);
        const double qs[2] = {0.1, 1.0 - 0.25 * opt.minAreaFraction};
        double levels[2];
        percentilesRaw<T>(raw, view.lut, qs, levels, 2, scratch.histogram);
        obs.backgroundLevel = levels[0];
        obs.barLevel = levels[1];
        for (int y = 0; y < raw.rows; ++y) {
            const T* r = raw.ptr<T>(y);
            float* o = coarse.ptr<float>(y);
            for (int x = 0; x < raw.cols; ++x) o[x] = rd(r[x]);
        }
    }
}

// The blob's principal axis, centre and width (full-resolution pixels) into obs; its extent along
// the axis, from the centre, into smin/smax. Scans the blob's bounding box only.
void blobAxis(const cv::Mat& labels, const Blob& blob, int sc, cv::Point crop, BarObservation& obs,
              double& smin, double& smax) {
    const int bx0 = blob.box.x, by0 = blob.box.y, bx1 = blob.box.x + blob.box.width,
              by1 = blob.box.y + blob.box.height;
    double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
    for (int y = by0; y < by1; ++y) {
        const int* l = labels.ptr<int>(y);
        for (int x = bx0; x < bx1; ++x)
            if (l[x] == blob.label)
                sx += x, sy += y, sxx += double(x) * x, syy += double(y) * y, sxy += double(x) * y;
    }
    const double N = blob.area, mx = sx / N, my = sy / N;
    const double cxx = sxx / N - mx * mx, cyy = syy / N - my * my, cxy = sxy / N - mx * my;
    const double ang = 0.5 * std::atan2(2 * cxy, cxx - cyy);
    obs.axisDir = {std::cos(ang), std::sin(ang)};
    obs.normalDir = {-obs.axisDir[1], obs.axisDir[0]};
    smin = 1e300, smax = -1e300;
    for (int y = by0; y < by1; ++y) {
        const int* l = labels.ptr<int>(y);
        for (int x = bx0; x < bx1; ++x)
            if (l[x] == blob.label) {
                const double s = (x - mx) * obs.axisDir[0] + (y - my) * obs.axisDir[1];
                smin = std::min(smin, s), smax = std::max(smax, s);
            }
    }
    const double offset = 0.5 * (sc - 1);  // coarse pixel centre in full-resolution pixels
    obs.centrePx = {mx * sc + offset + crop.x, my * sc + offset + crop.y};
    obs.widthPx = N / std::max(1.0, smax - smin + 1) * sc;
    smin *= sc, smax *= sc;
}

// Where the profiles go along the axis and how each is sampled across it.
struct ProfileLayout {
    double s0 = 0, step = 0;  // the first profile's position along the axis, and the spacing
    int count = 0;
    int dom = 0;  // the normal's dominant image axis (0: x, 1: y)
    double nd = 1, pitch = 1, halfLen = 0;
    int len = 0;  // samples per profile
    [[nodiscard]] double tOf(double j) const { return -halfLen + j * pitch; }
};

// The profiles' stretch: the blob less its end margins, inside the window; "" or why there is none.
const char* layProfiles(const BarObservation& obs, const ProfileOptions& opt, const ProfileWindow* window,
                        double smin, double smax, ProfileLayout& lay) {
    const double margin = opt.endMarginWidths * obs.widthPx + opt.outsidePx;
    double s0 = smin + margin, s1 = smax - margin;
    if (s1 <= s0) return "no bar: too little of it in view";
    double spacing = opt.spacingPx;
    if (window && window->halfLengthPx > 0) {
        const cv::Point2d d = window->centrePx - obs.centrePx;
        const double sw = d.x * obs.axisDir[0] + d.y * obs.axisDir[1];
        s0 = std::max(s0, sw - window->halfLengthPx);
        s1 = std::min(s1, sw + window->halfLengthPx);
        if (s1 <= s0) return "no bar at the measuring section";
        if (window->minProfiles > 1)
            spacing = std::max(2.0, std::min(spacing, (s1 - s0) / (window->minProfiles - 1)));
    }
    lay.s0 = s0;
    lay.count = std::min(static_cast<int>((s1 - s0) / spacing) + 1, opt.maxProfiles);
    lay.step = lay.count > 1 ? (s1 - s0) / (lay.count - 1) : 0.0;
    // Samples step one whole pixel along the normal's dominant image axis (pitch 1/|n_d| along
    // the normal), so they fall on pixel columns (rows) and are interpolated along the other axis
    // only. Interpolating across the edge would blur it beyond the model (up to +0.25 px^2), which
    // the fit absorbs in sigma, except where sigma cannot be fitted (a clipped bar): there it
    // pushed the edges outwards by 0.13 px each at gain 1.5.
    lay.dom = std::abs(obs.normalDir[0]) >= std::abs(obs.normalDir[1]) ? 0 : 1;
    lay.nd = obs.normalDir[lay.dom];
    lay.pitch = 1.0 / std::abs(lay.nd);
    lay.halfLen = std::ceil(profileHalfLengthPx(obs.widthPx, opt) / lay.pitch) * lay.pitch;
    lay.len = static_cast<int>(std::lround(2 * lay.halfLen / lay.pitch)) + 1;
    return "";
}

// Profile i's centre on the axis, moved along the normal onto a pixel column (row).
cv::Point2d profileCentre(const BarObservation& obs, const ProfileLayout& lay, double alongPx) {
    cv::Point2d P = obs.centrePx + cv::Point2d(alongPx * obs.axisDir[0], alongPx * obs.axisDir[1]);
    const double pd = lay.dom == 0 ? P.x : P.y;
    const double shift = (std::round(pd) - pd) / lay.nd;
    return P + cv::Point2d(shift * obs.normalDir[0], shift * obs.normalDir[1]);
}

// The profile's samples across the bar at P into prof, and the censored ones' floors; false
// when it leaves the image.
template <typename T>
bool sampleProfile(const cv::Mat& image, const PixelReader<T>& rd, const BarObservation& obs,
                   const ProfileLayout& lay, cv::Point2d P, float clip, std::vector<float>& prof,
                   std::vector<float>& floors) {
    for (int j = 0; j < lay.len; ++j) {
        const double t = lay.tOf(j);
        prof[j] = sampleBilinear<T>(image, rd, P.x + t * obs.normalDir[0], P.y + t * obs.normalDir[1], clip,
                                    floors[j]);
        if (!std::isfinite(prof[j])) return false;
    }
    return true;
}

// Coarse edges: the outermost crossings of the mid level, as positions along the profile. False
// when the profile starts or ends above the level (the bar wider than the profile, a bright blob
// at its end) or has no room between its crossings.
bool coarseEdges(const std::vector<float>& prof, double level, const ProfileLayout& lay, double& eLo,
                 double& eHi) {
    const int len = lay.len;
    int lo = 0, hi = len - 1;
    while (lo < len - 1 && prof[lo + 1] < level) ++lo;
    while (hi > 0 && prof[hi - 1] < level) --hi;
    // The fraction is kept inside the sample step so the guess stays on the profile.
    auto crossing = [&](int j, int k) {
        const double d = prof[k] - prof[j];
        return d > 1e-6 ? std::clamp((level - prof[j]) / d, 0.0, 1.0) : 0.5;
    };
    if (!(lo < hi - 1 && prof[lo] < level && prof[hi] < level)) return false;
    eLo = lay.tOf(lo + crossing(lo, lo + 1));
    eHi = lay.tOf(hi - crossing(hi, hi - 1));
    return true;
}

// One fitted edge into the profile's edge point; false when the fit failed or wandered off.
bool takeEdge(const EdgeFit& f, double guess, const BarObservation& obs, cv::Point2d P, EdgePoint& e) {
    if (!(f.ok && std::abs(f.edgePx - guess) < 3.0)) return false;
    e.px = P + cv::Point2d(f.edgePx * obs.normalDir[0], f.edgePx * obs.normalDir[1]);
    e.positionSigmaPx = f.edgeSigmaPx;
    e.sigmaPx = f.sigmaPx;
    e.residual = f.rmsResidual;
    return true;
}

// Each edge fitted in a window of its own (outsidePx beyond the edge, `in` inside): bp's edges,
// or false. A window a quarter or more clipped is kept in scratch.clippedEdges for
// fitClippedEdges; an unclipped edge's fitted blur goes to scratch.edgeBlurs.
bool fitSeparateEdges(const std::vector<float>& prof, const std::vector<float>& floors,
                      const ProfileLayout& lay, const BarObservation& obs, cv::Point2d P,
                      const double guesses[2], double in, const ProfileOptions& opt, const EdgeFitOptions& fo,
                      BarProfile& bp, ProfileScratch& scratch) {
    for (int side = 0; side < 2; ++side) {
        const double guess = guesses[side];
        const int barSide = side == 0 ? +1 : -1;
        const double a = side == 0 ? guess - opt.outsidePx : guess - in;
        const double b = side == 0 ? guess + in : guess + opt.outsidePx;
        const int ja = std::max(0, static_cast<int>(std::floor((a + lay.halfLen) / lay.pitch)));
        const int jb = std::min(lay.len - 1, static_cast<int>(std::ceil((b + lay.halfLen) / lay.pitch)));
        if (jb - ja < 7) return false;
        const size_t n = static_cast<size_t>(jb - ja + 1);
        const std::span<const float> win(prof.data() + ja, n), winFloors(floors.data() + ja, n);
        size_t clipped = 0;
        for (const float v : win) clipped += v >= fo.clipLevel;
        if (clipHidesBlur(clipped, n)) {
            ClippedEdgeWindow c;
            c.profile = obs.profiles.size();
            c.side = side;
            c.offset = scratch.clippedSamples.size();
            c.length = n;
            c.x0 = lay.tOf(ja);
            c.guessPx = guess;
            c.centrePx = P;
            c.options = fo;
            scratch.clippedSamples.insert(scratch.clippedSamples.end(), win.begin(), win.end());
            scratch.clippedFloors.insert(scratch.clippedFloors.end(), winFloors.begin(), winFloors.end());
            scratch.clippedEdges.push_back(c);
            continue;
        }
        const EdgeFit f = fitEdge(win, lay.tOf(ja), barSide, guess, fo, winFloors);
        if (!takeEdge(f, guess, obs, P, bp.edge[side])) return false;
        if (fo.fitSigma) scratch.edgeBlurs.push_back(f.sigmaPx);
    }
    return true;
}

// A kept clipped window fitted with `fo`.
EdgeFit fitClippedWindow(const ClippedEdgeWindow& c, const EdgeFitOptions& fo,
                         const ProfileScratch& scratch) {
    return fitEdge(std::span<const float>(scratch.clippedSamples.data() + c.offset, c.length), c.x0,
                   c.side == 0 ? +1 : -1, c.guessPx, fo,
                   std::span<const float>(scratch.clippedFloors.data() + c.offset, c.length));
}

// The blur for the clipped edge windows: the median of the bar's unclipped edges' own fits, where
// at least kEnoughEdges of its edges are unclipped (the blur is the optics' near one image point);
// the configured lens blur otherwise. A wrong blur held costs a clipped edge about half the blur's
// error (edge-level simulation, gain 1.5, 1 % noise: 0.14 px inwards per edge holding 1.3 for
// 1.0, 0.17 px outwards holding 0.8), so the configured guess alone does not protect a bar that
// clips only in part. A bar clipped all along has no unclipped edge: its clipped windows could
// each fit their own blur (they see the whole outer ramp), but on the rendered station the
// median of those fits came out 0.986 for 1.0 (noise, scale texture) and moved the edges 0.01 px
// outwards (saturated geometry 0.130 mm RMS against 0.106 with the configured blur, which is the
// renderer's), so the configured blur is kept there.
double sharedClippedBlur(const ProfileOptions& opt, ProfileScratch& scratch) {
    constexpr size_t kEnoughEdges = 8;
    if (scratch.edgeBlurs.size() >= kEnoughEdges) return median(scratch.edgeBlurs, scratch.medianCopy);
    return opt.sigmaGuessPx;
}

// The clipped edge windows kept by fitSeparateEdges, fitted with the bar's shared blur held.
void fitClippedEdges(const ProfileOptions& opt, BarObservation& obs, ProfileScratch& scratch) {
    if (scratch.clippedEdges.empty()) return;
    const double sigma = sharedClippedBlur(opt, scratch);
    for (const ClippedEdgeWindow& c : scratch.clippedEdges) {
        BarProfile& bp = obs.profiles[c.profile];
        if (!bp.ok) continue;  // its other edge failed
        EdgeFitOptions fo = c.options;
        fo.sigmaGuessPx = sigma;
        fo.fitSigma = false;
        bp.ok = takeEdge(fitClippedWindow(c, fo, scratch), c.guessPx, obs, c.centrePx, bp.edge[c.side]);
    }
}

// A profile across a thin bar, kept for the fits after the profile loop.
struct ThinProfile {
    size_t index = 0;
    cv::Point2d centre;
    double x0 = 0, guess[2] = {0, 0};
    std::vector<float> samples, floors;
    EdgeFitOptions options;
};

// Thin bar: the blur is one for the whole bar (the optics near one image point), and one profile
// alone cannot tell a wider bar from more blur (4 px at sigma 1.5, 1 % noise: edges off by 0.4 px
// with sigma free; unbiased with it known). So every profile is fitted with one blur: the lens
// blur as configured, or (thinBarFitsBlur) the one the profiles agree on when each fits its own
// (weighted by how sharply it fixes sigma: a weighted median, robust to a spoiled profile).
double sharedThinBlur(const std::vector<ThinProfile>& thin, const ProfileOptions& opt) {
    std::vector<std::pair<double, double>> sigmas;  // (sigma, information)
    for (const ThinProfile& tp : thin) {
        if (!opt.thinBarFitsBlur) break;  // the lens blur as configured
        const BarFit f = fitBarProfile(tp.samples, tp.x0, tp.guess[0], tp.guess[1], tp.options, tp.floors);
        if (f.ok && f.sigmaInformation > 0) sigmas.emplace_back(f.sigmaPx, f.sigmaInformation);
    }
    double sigma = opt.sigmaGuessPx;
    if (sigmas.empty()) return sigma;
    std::sort(sigmas.begin(), sigmas.end());
    double total = 0, acc = 0;
    for (const auto& sw : sigmas) total += sw.second;
    for (const auto& sw : sigmas) {
        acc += sw.second;
        if (acc >= 0.5 * total) return sw.first;
    }
    return sigma;
}

void fitThinProfiles(const std::vector<ThinProfile>& thin, const ProfileOptions& opt, BarObservation& obs) {
    const double sigma = sharedThinBlur(thin, opt);
    for (const ThinProfile& tp : thin) {
        EdgeFitOptions fo = tp.options;
        fo.sigmaGuessPx = sigma;
        fo.fitSigma = false;
        const BarFit f = fitBarProfile(tp.samples, tp.x0, tp.guess[0], tp.guess[1], fo, tp.floors);
        BarProfile& bp = obs.profiles[tp.index];
        bp.ok =
            f.ok && std::abs(f.edgePx[0] - tp.guess[0]) < 3.0 && std::abs(f.edgePx[1] - tp.guess[1]) < 3.0;
        if (!bp.ok) continue;
        bp.edgeCorrelation = f.edgeCorrelation;
        for (int side = 0; side < 2; ++side) {
            bp.edge[side].px =
                tp.centre + cv::Point2d(f.edgePx[side] * obs.normalDir[0], f.edgePx[side] * obs.normalDir[1]);
            bp.edge[side].positionSigmaPx = f.edgeSigmaPx[side];
            bp.edge[side].sigmaPx = sigma;
            bp.edge[side].residual = f.rmsResidual;
        }
    }
}

// One profile at P: coarse edges, then both edges fitted separately, or (a thin bar) kept in
// `thin` for the whole-profile fit. bp.ok says whether it has two clean edges (thin: decided later).
void fitProfile(const std::vector<float>& prof, const std::vector<float>& floors, double level,
                const ProfileLayout& lay, const ProfileOptions& opt, const BarObservation& obs, cv::Point2d P,
                BarProfile& bp, std::vector<ThinProfile>& thin, ProfileScratch& scratch) {
    double guesses[2];
    if (!coarseEdges(prof, level, lay, guesses[0], guesses[1])) return;
    const double eLo = guesses[0], eHi = guesses[1];
    const double width = eHi - eLo;
    const double room = 0.5 * width - 2.0 * opt.sigmaGuessPx + 1.0;
    const double in = std::max(2.0, std::min(opt.insidePx, room));
    EdgeFitOptions fo;
    fo.sigmaGuessPx = opt.sigmaGuessPx;
    fo.clipLevel = opt.clipLevel;
    fo.barWidthPx = width;
    fo.samplePitchPx = lay.pitch;
    // Too narrow for two windows: each would see the other edge's blur or too little of the
    // plateau to tell step, limb rise and blur apart (5.7 px: +-0.3 px per edge). One model of
    // the whole cross-section instead (fitted after the profile loop).
    if (room < opt.minSeparateInsidePx) {
        const int ja =
            std::max(0, static_cast<int>(std::floor((eLo - opt.outsidePx + lay.halfLen) / lay.pitch)));
        const int jb = std::min(lay.len - 1,
                                static_cast<int>(std::ceil((eHi + opt.outsidePx + lay.halfLen) / lay.pitch)));
        ThinProfile tp;
        tp.index = obs.profiles.size();
        tp.centre = P;
        tp.x0 = lay.tOf(ja);
        tp.guess[0] = eLo, tp.guess[1] = eHi;
        tp.samples.assign(prof.begin() + ja, prof.begin() + jb + 1);
        tp.floors.assign(floors.begin() + ja, floors.begin() + jb + 1);
        tp.options = fo;
        thin.push_back(std::move(tp));
        bp.ok = false;  // decided by fitThinProfiles
        return;
    }
    bp.ok = fitSeparateEdges(prof, floors, lay, obs, P, guesses, in, opt, fo, bp, scratch);
}

// Spoiled profiles (steam, scale, the head): a fit much worse than the others, or an edge off the
// line the other profiles draw.
void rejectSpoiled(const ProfileOptions& opt, ProfileScratch& scratch, BarObservation& obs) {
    std::vector<double>& resid = scratch.residuals;
    resid.clear();
    for (const BarProfile& p : obs.profiles)
        if (p.ok) resid.push_back(std::max(p.edge[0].residual, p.edge[1].residual));
    const double medRes = median(resid, scratch.medianCopy);
    for (BarProfile& p : obs.profiles)
        if (p.ok && std::max(p.edge[0].residual, p.edge[1].residual) > opt.maxResidualFactor * medRes + 1e-3)
            p.ok = false;
    for (int side = 0; side < 2; ++side) {
        std::vector<double>& t = scratch.offsets;
        t.assign(obs.profiles.size(), 0.0);
        for (size_t i = 0; i < t.size(); ++i) {
            const cv::Point2d d = obs.profiles[i].edge[side].px - obs.centrePx;
            t[i] = d.x * obs.normalDir[0] + d.y * obs.normalDir[1];
        }
        rejectOffCurve(obs.profiles, t, opt.maxEdgeDeviationPx, scratch);
    }
}

// The coarse search: the largest blob above the mid level between background and bar, its axis
// and width; the level, the crop and the blob's extent along the axis for the profiles. "" or why
// there is no bar.
template <typename T>
const char* coarseSearch(const LinearView& view, const ProfileOptions& opt, const ProfileWindow* window,
                         ProfileScratch& scratch, BarObservation& obs, double& level, double& smin,
                         double& smax) {
    const int sc = std::max(1, opt.coarseScale);
    const cv::Rect crop = searchCrop(view.image, opt, window, sc);
    const cv::Mat searched = view.image(crop);
    const cv::Size coarseSize(searched.cols / sc, searched.rows / sc);
    cv::Mat coarse = sizedView(scratch.coarse, coarseSize, CV_32F);
    coarseImage<T>(view, searched, opt, scratch, coarse, obs);
    if (obs.barLevel - obs.backgroundLevel < opt.minContrast)
        return "no bar: nothing brighter than the background";
    level = obs.backgroundLevel + 0.5 * (obs.barLevel - obs.backgroundLevel);
    cv::Mat mask = sizedView(scratch.mask, coarseSize, CV_8U);
    cv::compare(coarse, level, mask, cv::CMP_GT);
    cv::Mat labels = sizedView(scratch.labels, coarseSize, CV_32S);
    const Blob blob = largestBlob(mask, labels, scratch.blobParents, scratch.blobs);
    if (blob.label == 0 || blob.area < opt.minAreaFraction * coarse.total())
        return "no bar: the brightest blob is too small";
    blobAxis(labels, blob, sc, crop.tl(), obs, smin, smax);
    if (obs.widthPx < 3.0) return "no bar: the blob is thinner than 3 pixels";
    return "";
}

// coarse blob -> principal axis -> profiles sampled across it -> edges fitted (separately, or the
// whole profile of a thin bar) -> spoiled profiles rejected.
template <typename T>
void observeBarT(const LinearView& view, const ProfileOptions& opt, const ProfileWindow* window,
                 BarObservation& obs, ProfileScratch& scratch) {
    resetObservation(obs);
    double level = 0, smin = 0, smax = 0;
    ProfileLayout lay;
    const char* why = coarseSearch<T>(view, opt, window, scratch, obs, level, smin, smax);
    if (!*why) why = layProfiles(obs, opt, window, smin, smax, lay);
    if (*why) {
        obs.why = why;
        return;
    }
    const PixelReader<T> rd{view.lut};
    std::vector<float>& prof = scratch.samples;
    std::vector<float>& floors = scratch.floors;
    prof.assign(static_cast<size_t>(lay.len), 0.0f);
    floors.assign(static_cast<size_t>(lay.len), 0.0f);
    scratch.clippedEdges.clear();
    scratch.clippedSamples.clear();
    scratch.clippedFloors.clear();
    scratch.edgeBlurs.clear();
    const float clip = static_cast<float>(std::min(opt.clipLevel, 1e30));
    obs.profiles.reserve(static_cast<size_t>(lay.count));
    std::vector<ThinProfile> thin;
    for (int i = 0; i < lay.count; ++i) {
        BarProfile bp;
        bp.alongPx = lay.s0 + lay.step * i;
        const cv::Point2d P = profileCentre(obs, lay, bp.alongPx);
        if (sampleProfile<T>(view.image, rd, obs, lay, P, clip, prof, floors))
            fitProfile(prof, floors, level, lay, opt, obs, P, bp, thin, scratch);
        obs.profiles.push_back(bp);
    }
    fitClippedEdges(opt, obs, scratch);
    if (!thin.empty()) fitThinProfiles(thin, opt, obs);
    rejectSpoiled(opt, scratch, obs);
    for (const BarProfile& p : obs.profiles) obs.okCount += p.ok ? 1 : 0;
    obs.found = obs.okCount > 0;
    if (!obs.found) obs.why = "no bar: no profile gave two clean edges";
}

}  // namespace

void observeBar(const LinearView& view, const ProfileOptions& opt, const ProfileWindow* window,
                BarObservation& out, ProfileScratch& scratch) {
    switch (view.image.type()) {
        case CV_32F:
            return observeBarT<float>(view, opt, window, out, scratch);
        case CV_8U:
            CV_Assert(view.lut);
            return observeBarT<uchar>(view, opt, window, out, scratch);
        case CV_16U:
            CV_Assert(view.lut);
            return observeBarT<ushort>(view, opt, window, out, scratch);
        default:
            break;
    }
    CV_Error(cv::Error::StsUnsupportedFormat, "observeBar: CV_32F, CV_8U or CV_16U single-channel");
}

BarObservation observeBar(const LinearView& view, const ProfileOptions& opt, const ProfileWindow* window) {
    ProfileScratch scratch;
    BarObservation out;
    observeBar(view, opt, window, out, scratch);
    return out;
}

}  // namespace hotgauge::measure
