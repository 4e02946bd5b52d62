// Checkerboard detection: OpenCV's detector, subpixel refinement and the canonical corner order.
#include <algorithm>
#include <array>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>

#include "core/calibration.h"
#include "core/image_util.h"

namespace hotgauge::calib {
namespace {

// The quick first look (OpenCV's classic detector with its fast check) is at a scale no wider
// than this: it finds a board in full view in ~20 ms, and gives up within ~1.5 s on a shot whose
// board is not of the given size or not wholly in view, where at full resolution the classic
// detector's search took 20 s (1352 px) to 2 minutes (2704 px) per shot. Small squares it misses
// at that scale are left to the second look, findChessboardCornersSB at full resolution, whose
// cost is bounded by the image (0.4-1 s at these sizes, found or not). Nothing slower is tried.
constexpr int kQuickMaxWidthPx = 700;

// The image reduced to at most kQuickMaxWidthPx wide, and the integer factor it was reduced by.
int quickScale(const cv::Mat& grey, cv::Mat& small) {
    int scale = 1;
    while (grey.cols / scale > kQuickMaxWidthPx) ++scale;
    if (scale > 1)
        cv::resize(grey, small, cv::Size(grey.cols / scale, grey.rows / scale), 0, 0, cv::INTER_AREA);
    else
        small = grey;
    return scale;
}

constexpr int kQuickFlags =
    cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_FAST_CHECK;

cv::Mat toGrey8(const cv::Mat& image) {
    cv::Mat grey;
    toGrey(image, grey);
    if (grey.depth() != CV_8U) {
        double lo = 0, hi = 0;
        cv::minMaxLoc(grey, &lo, &hi);
        cv::Mat g8;
        grey.convertTo(g8, CV_8U, hi > lo ? 255.0 / (hi - lo) : 1.0, hi > lo ? -lo * 255.0 / (hi - lo) : 0.0);
        return g8;
    }
    return grey;
}

// How the detected grid maps onto the board's: optional transpose, then mirrors of x and y.
struct Labelling {
    bool transpose, flipX, flipY;
};

// The detected grid (`cols` corners per row) re-indexed in board order under a labelling.
std::vector<cv::Point2f> relabel(const std::vector<cv::Point2f>& det, int cols, const Labelling& l, int nx,
                                 int ny) {
    std::vector<cv::Point2f> out(static_cast<size_t>(nx * ny));
    for (int by = 0; by < ny; ++by) {
        for (int bx = 0; bx < nx; ++bx) {
            int x = l.flipX ? nx - 1 - bx : bx;
            int y = l.flipY ? ny - 1 - by : by;
            int c = l.transpose ? y : x;
            int r = l.transpose ? x : y;
            out[static_cast<size_t>(by * nx + bx)] = det[static_cast<size_t>(r * cols + c)];
        }
    }
    return out;
}

// Mean grey level of a small box around p; NaN when the box leaves the image.
double sampleMean(const cv::Mat& grey, cv::Point2d p, int half) {
    const int x0 = static_cast<int>(std::lround(p.x)) - half;
    const int y0 = static_cast<int>(std::lround(p.y)) - half;
    const cv::Rect box(x0, y0, 2 * half + 1, 2 * half + 1);
    if ((box & cv::Rect(0, 0, grey.cols, grey.rows)) != box) return std::numeric_limits<double>::quiet_NaN();
    return cv::mean(grey(box))[0];
}

// Pixel position of a point given in board-grid units (corner spacing 1), from a homography
// fitted to the 3 x 3 corners nearest it: local enough that lens distortion does not matter.
cv::Point2d gridToPixel(const std::vector<cv::Point2f>& c, int nx, int ny, cv::Point2d g) {
    const int x0 = std::clamp(static_cast<int>(std::floor(g.x)) - 1, 0, nx - 3);
    const int y0 = std::clamp(static_cast<int>(std::floor(g.y)) - 1, 0, ny - 3);
    std::vector<cv::Point2f> src, dst;
    for (int y = y0; y < y0 + 3; ++y) {
        for (int x = x0; x < x0 + 3; ++x) {
            src.emplace_back(static_cast<float>(x), static_cast<float>(y));
            dst.push_back(c[static_cast<size_t>(y * nx + x)]);
        }
    }
    const cv::Mat H = cv::findHomography(src, dst, 0);
    if (H.empty()) return {std::numeric_limits<double>::quiet_NaN(), 0};
    std::vector<cv::Point2d> in{g}, out;
    cv::perspectiveTransform(in, out, H);
    return out[0];
}

// Darkness of the outer corner square at grid corner (cx, cy) in {0, nx-1} x {0, ny-1}: the
// mean of its two inward neighbours minus its own grey level (positive when it is black).
double cornerSquareDarkness(const std::vector<cv::Point2f>& c, int nx, int ny, const cv::Mat& grey, int cx,
                            int cy, int half) {
    const double ox = cx == 0 ? -0.5 : nx - 0.5;  // centre of the corner square, grid units
    const double oy = cy == 0 ? -0.5 : ny - 0.5;
    const double ix = cx == 0 ? 1.0 : -1.0;  // inwards
    const double iy = cy == 0 ? 1.0 : -1.0;
    const double own = sampleMean(grey, gridToPixel(c, nx, ny, {ox, oy}), half);
    const double n1 = sampleMean(grey, gridToPixel(c, nx, ny, {ox + ix, oy}), half);
    const double n2 = sampleMean(grey, gridToPixel(c, nx, ny, {ox, oy + iy}), half);
    return 0.5 * (n1 + n2) - own;
}

// Sign of the board's z in the camera: positive when x cross y (in image coordinates, y down)
// points into the image, i.e. away from the camera, averaged over the grid.
double handedness(const std::vector<cv::Point2f>& c, int nx, int ny) {
    double sum = 0;
    for (int y = 0; y + 1 < ny; ++y) {
        for (int x = 0; x + 1 < nx; ++x) {
            const cv::Point2f o = c[static_cast<size_t>(y * nx + x)];
            const cv::Point2f dx = c[static_cast<size_t>(y * nx + x + 1)] - o;
            const cv::Point2f dy = c[static_cast<size_t>((y + 1) * nx + x)] - o;
            sum += static_cast<double>(dx.x) * dy.y - static_cast<double>(dx.y) * dy.x;
        }
    }
    return sum;
}

double minCornerSpacingPx(const std::vector<cv::Point2f>& c, int cols, int rows) {
    double best = 1e30;
    for (int r = 0; r < rows; ++r) {
        for (int k = 0; k < cols; ++k) {
            const cv::Point2f p = c[static_cast<size_t>(r * cols + k)];
            if (k + 1 < cols)
                best = std::min(best,
                                static_cast<double>(cv::norm(c[static_cast<size_t>(r * cols + k + 1)] - p)));
            if (r + 1 < rows)
                best = std::min(
                    best, static_cast<double>(cv::norm(c[static_cast<size_t>((r + 1) * cols + k)] - p)));
        }
    }
    return best;
}

}  // namespace

std::vector<cv::Point3f> boardObjectPoints(const BoardSpec& board) {
    std::vector<cv::Point3f> pts;
    pts.reserve(static_cast<size_t>(boardCornerCount(board)));
    for (int y = 0; y < board.innerCornersY; ++y) {
        for (int x = 0; x < board.innerCornersX; ++x) {
            pts.emplace_back(static_cast<float>(x * board.squareMm), static_cast<float>(y * board.squareMm),
                             0.0f);
        }
    }
    return pts;
}

int boardCornerCount(const BoardSpec& board) { return board.innerCornersX * board.innerCornersY; }

OrderResult orderCornersCanonically(const std::vector<cv::Point2f>& detected, const BoardSpec& board,
                                    const cv::Mat& grey) {
    OrderResult res;
    const int nx = board.innerCornersX, ny = board.innerCornersY;
    if (nx < 3 || ny < 3 || static_cast<int>(detected.size()) != nx * ny) {
        res.error =
            "expected " + std::to_string(nx * ny) + " corners, got " + std::to_string(detected.size());
        return res;
    }
    const int squaresX = nx + 1, squaresY = ny + 1;
    if ((squaresX % 2) == (squaresY % 2)) {
        res.error = "a board of " + std::to_string(squaresX) + " x " + std::to_string(squaresY) +
                    " squares looks the same turned half round; use one with an even and an odd count";
        return res;
    }
    // Detected grid as OpenCV returns it for patternSize(nx, ny): ny rows of nx corners.
    const int cols = nx, rows = ny;
    const int half = std::max(1, static_cast<int>(0.15 * minCornerSpacingPx(detected, cols, rows)));

    struct Candidate {
        std::vector<cv::Point2f> corners;
        double score;
    };
    std::vector<Candidate> right;  // right-handed labellings
    for (int t = 0; t < (nx == ny ? 2 : 1); ++t) {
        for (int fx = 0; fx < 2; ++fx) {
            for (int fy = 0; fy < 2; ++fy) {
                std::vector<cv::Point2f> c = relabel(detected, cols, {t == 1, fx == 1, fy == 1}, nx, ny);
                if (handedness(c, nx, ny) <= 0) continue;
                // Square (i, j), counted from corner 0's square, is black when i + j is even.
                double score = 0;
                int samples = 0;
                for (int cy : {0, ny - 1}) {
                    for (int cx : {0, nx - 1}) {
                        const int i = cx == 0 ? 0 : squaresX - 1, j = cy == 0 ? 0 : squaresY - 1;
                        const double expectBlack = ((i + j) % 2 == 0) ? 1.0 : -1.0;
                        const double d = cornerSquareDarkness(c, nx, ny, grey, cx, cy, half);
                        if (std::isnan(d)) continue;
                        score += expectBlack * d;
                        ++samples;
                    }
                }
                right.push_back({std::move(c), samples > 0 ? score / samples : 0.0});
            }
        }
    }
    if (right.empty()) {
        res.error = "the corner grid is degenerate (no consistent handedness)";
        return res;
    }
    std::sort(right.begin(), right.end(),
              [](const Candidate& a, const Candidate& b) { return a.score > b.score; });
    // The right labelling sees every corner square with its expected colour (score ~ +contrast),
    // its half-turn sees every one wrong (~ -contrast). Demand a clear decision.
    const double margin = right.size() > 1 ? right[0].score - right[1].score : right[0].score;
    if (!(right[0].score > 4.0) || !(margin > 8.0)) {
        res.error =
            "cannot tell which end of the board is which: the outer corner squares show no clear "
            "black/white contrast (contrast " +
            std::to_string(static_cast<int>(right[0].score)) +
            " grey levels; the board's white margin must be visible)";
        return res;
    }
    res.ok = true;
    res.cornersPx = std::move(right[0].corners);
    return res;
}

std::optional<BoardSpec> suggestBoardSize(const cv::Mat& image, const BoardSpec& board) {
    if (image.empty() || board.innerCornersX < 4 || board.innerCornersY < 4) return std::nullopt;
    BoardSpec meant = board;
    --meant.innerCornersX;
    --meant.innerCornersY;
    const cv::Mat grey = toGrey8(image);
    cv::Mat small;
    quickScale(grey, small);
    std::vector<cv::Point2f> corners;
    const cv::Size pattern(meant.innerCornersX, meant.innerCornersY);
    try {
        // A board lying at 5 m has squares too small for the quick look: the full-resolution
        // detector then, without its exhaustive search (bounded, a few hundred ms).
        if (!cv::findChessboardCorners(small, pattern, corners, kQuickFlags) &&
            !cv::findChessboardCornersSB(grey, pattern, corners, 0))
            return std::nullopt;
    } catch (const cv::Exception&) {
        return std::nullopt;
    }
    return meant;
}

BoardDetection detectBoard(const cv::Mat& image, const BoardSpec& board) {
    BoardDetection det;
    if (image.empty()) {
        det.error = "empty image";
        return det;
    }
    const cv::Size pattern(board.innerCornersX, board.innerCornersY);
    const cv::Mat grey = toGrey8(image);
    std::vector<cv::Point2f> corners;
    bool found = false;
    try {
        cv::Mat small;
        const int scale = quickScale(grey, small);
        found = cv::findChessboardCorners(small, pattern, corners, kQuickFlags);
        if (found) {
            // Pixel centres: full = (small + 0.5) * scale - 0.5.
            for (cv::Point2f& p : corners) {
                p = (p + cv::Point2f(0.5f, 0.5f)) * static_cast<float>(scale) - cv::Point2f(0.5f, 0.5f);
            }
        }
        if (!found) found = cv::findChessboardCornersSB(grey, pattern, corners, cv::CALIB_CB_EXHAUSTIVE);
        if (!found) {
            det.error = "checkerboard of " + std::to_string(pattern.width) + " x " +
                        std::to_string(pattern.height) + " inner corners not found";
            return det;
        }
        const double spacing = minCornerSpacingPx(corners, pattern.width, pattern.height);
        if (spacing < 6.0) {
            det.error = "checkerboard squares too small in the image (" + std::to_string(spacing) + " px)";
            return det;
        }
        // Half window well inside a square so no neighbouring corner enters it.
        const int win = std::clamp(static_cast<int>(0.35 * spacing), 2, 25);
        cv::cornerSubPix(grey, corners, cv::Size(win, win), cv::Size(-1, -1),
                         cv::TermCriteria(cv::TermCriteria::EPS | cv::TermCriteria::COUNT, 100, 1e-4));
    } catch (const cv::Exception& e) {
        det.error = std::string("OpenCV: ") + e.what();
        return det;
    }
    OrderResult ordered = orderCornersCanonically(corners, board, grey);
    if (!ordered.ok) {
        det.error = ordered.error;
        return det;
    }
    det.found = true;
    det.cornersPx = std::move(ordered.cornersPx);
    return det;
}

}  // namespace hotgauge::calib
