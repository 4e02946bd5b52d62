// Registration maps: grid -> left pixel and ideal left pixel -> board homography -> right pixel.
#include "core/measure/registration.h"

#include <algorithm>

namespace hotgauge::measure {

cv::Point2d undistortIdeal(const CameraModel& cam, const cv::Point2d& px) {
    const cv::Point2d n = cam.pixelToNormalised(px);
    const Intrinsics& in = cam.intrinsics;
    return {in.fxPx * n.x + in.cxPx, in.fyPx * n.y + in.cyPx};
}

cv::Point2d distortIdeal(const CameraModel& cam, const cv::Point2d& ideal) {
    const Intrinsics& in = cam.intrinsics;
    return cam.normalisedToPixel({(ideal.x - in.cxPx) / in.fxPx, (ideal.y - in.cyPx) / in.fyPx});
}

void registrationMaps(const CameraModel& left, const CameraModel& right, const cv::Matx33d& rightToLeft,
                      const RegistrationGrid& grid, cv::Size size, cv::Mat* leftMap, cv::Mat& rightMap) {
    CV_Assert(size.width > 0 && size.height > 0);
    rightMap.create(size, CV_32FC2);
    if (leftMap) leftMap->create(size, CV_32FC2);
    const cv::Matx33d leftToRight = rightToLeft.inv();
    constexpr int kGrid = 8;
    const int W = size.width;
    auto rows = [&](const cv::Range& range) {
        for (int y = range.start; y < range.end; ++y) {
            cv::Vec2f* pl = leftMap ? leftMap->ptr<cv::Vec2f>(y) : nullptr;
            cv::Vec2f* pr = rightMap.ptr<cv::Vec2f>(y);
            // a: the left frame's pixel, b: the right frame's, for grid column x.
            auto exact = [&](int x, cv::Point2d& a, cv::Point2d& b) {
                const cv::Point2d p =
                    grid.origin + cv::Point2d(x * grid.u[0] + y * grid.n[0], x * grid.u[1] + y * grid.n[1]);
                const cv::Point2d ideal = grid.leftIdeal ? p : undistortIdeal(left, p);
                a = grid.leftIdeal ? distortIdeal(left, p) : p;
                const cv::Vec3d h = leftToRight * cv::Vec3d(ideal.x, ideal.y, 1.0);
                b = distortIdeal(right, {h[0] / h[2], h[1] / h[2]});
            };
            auto put = [&](int x, const cv::Point2d& a, const cv::Point2d& b) {
                if (pl) pl[x] = cv::Vec2f(static_cast<float>(a.x), static_cast<float>(a.y));
                pr[x] = cv::Vec2f(static_cast<float>(b.x), static_cast<float>(b.y));
            };
            cv::Point2d a0, b0, a1, b1;
            exact(0, a0, b0);
            for (int x0 = 0; x0 < W - 1; x0 += kGrid) {
                const int x1 = std::min(x0 + kGrid, W - 1);
                exact(x1, a1, b1);
                const double inv = 1.0 / (x1 - x0);
                for (int x = x0; x < x1; ++x) {
                    const double f = (x - x0) * inv;
                    put(x, a0 + f * (a1 - a0), b0 + f * (b1 - b0));
                }
                a0 = a1, b0 = b1;
            }
            put(W - 1, a0, b0);
        }
    };
    // A whole frame is worth the worker threads; a band along the bar is not.
    if (static_cast<double>(size.area()) > 1e6)
        cv::parallel_for_(cv::Range(0, size.height), rows);
    else
        rows(cv::Range(0, size.height));
}

namespace {

// OpenCV's bilinear remap tables (imgwarp.cpp: INTER_BITS 5, initInterTab2D for INTER_LINEAR):
// per 1/32 px fraction (fy, fx) the weights (1-y)(1-x), (1-y)x, y(1-x), yx in float.
constexpr int kInterBits = 5, kInterTab = 1 << kInterBits;
struct BilinearTable {
    float w[kInterTab * kInterTab][4];
    BilinearTable() {
        float t[kInterTab][2];
        const float scale = 1.f / kInterTab;
        for (int i = 0; i < kInterTab; ++i) {
            const float x = static_cast<float>(i) * scale;
            t[i][0] = 1.f - x, t[i][1] = x;
        }
        for (int i = 0; i < kInterTab; ++i)
            for (int j = 0; j < kInterTab; ++j)
                for (int k1 = 0; k1 < 2; ++k1)
                    for (int k2 = 0; k2 < 2; ++k2) w[i * kInterTab + j][k1 * 2 + k2] = t[i][k1] * t[j][k2];
    }
};

inline int clipIndex(int x, int n) { return x >= 0 ? (x < n ? x : n - 1) : 0; }
inline short saturateShort(int v) { return static_cast<short>(std::clamp(v, -32768, 32767)); }

}  // namespace

void remapLinearReplicate(const cv::Mat& src, const cv::Mat& map, cv::Mat& dst) {
    CV_Assert(src.type() == CV_32F && map.type() == CV_32FC2 && !src.empty());
    static const BilinearTable table;  // immutable once built
    dst.create(map.size(), CV_32F);
    const int W = src.cols, H = src.rows;
    const size_t step = src.step1();
    const float* S0 = src.ptr<float>();
    for (int y = 0; y < map.rows; ++y) {
        const cv::Vec2f* m = map.ptr<cv::Vec2f>(y);
        float* d = dst.ptr<float>(y);
        for (int x = 0; x < map.cols; ++x) {
            // cvRound of the coordinate in 1/32 px; the pixel and the fraction, as OpenCV splits it.
            const int X = cvRound(m[x][0] * kInterTab), Y = cvRound(m[x][1] * kInterTab);
            const int sx = saturateShort(X >> kInterBits), sy = saturateShort(Y >> kInterBits);
            const float* w = table.w[(Y & (kInterTab - 1)) * kInterTab + (X & (kInterTab - 1))];
            const int x0 = clipIndex(sx, W), x1 = clipIndex(sx + 1, W);
            const int y0 = clipIndex(sy, H), y1 = clipIndex(sy + 1, H);
            const float v0 = S0[y0 * step + x0], v1 = S0[y0 * step + x1];
            const float v2 = S0[y1 * step + x0], v3 = S0[y1 * step + x1];
            d[x] = v0 * w[0] + v1 * w[1] + v2 * w[2] + v3 * w[3];
        }
    }
}

}  // namespace hotgauge::measure
