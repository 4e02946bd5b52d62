// Registration maps: per left pixel, undistort (left), H^-1 of the board, distort (right).
#include "core/fusion/registration.h"

#include <opencv2/imgproc.hpp>

namespace hotgauge::fusion {

void registrationMap(const CameraModel& left, const CameraModel& right, const measure::VirtualBoard& board,
                     const cv::Rect& roi, cv::Mat& map) {
    map.create(roi.height, roi.width, CV_32FC2);
    const cv::Matx33d leftToRight = board.rightToLeft.inv();
    const Intrinsics& il = left.intrinsics;
    const Intrinsics& ir = right.intrinsics;
    cv::parallel_for_(cv::Range(0, roi.height), [&](const cv::Range& range) {
        for (int y = range.start; y < range.end; ++y) {
            cv::Vec2f* out = map.ptr<cv::Vec2f>(y);
            for (int x = 0; x < roi.width; ++x) {
                // The same steps as measure.cpp's undistortIdeal / applyH / distortIdeal.
                const cv::Point2d n = left.pixelToNormalised({static_cast<double>(roi.x + x), static_cast<double>(roi.y + y)});
                const cv::Vec3d ideal(il.fxPx * n.x + il.cxPx, il.fyPx * n.y + il.cyPx, 1.0);
                const cv::Vec3d h = leftToRight * ideal;
                const cv::Point2d ri(h[0] / h[2], h[1] / h[2]);
                const cv::Point2d px = right.normalisedToPixel({(ri.x - ir.cxPx) / ir.fxPx, (ri.y - ir.cyPx) / ir.fyPx});
                out[x] = cv::Vec2f(static_cast<float>(px.x), static_cast<float>(px.y));
            }
        }
    });
}

void applyRegistration(const cv::Mat& right, const cv::Mat& map, cv::Mat& registered) {
    cv::remap(right, registered, map, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
}

}  // namespace hotgauge::fusion
