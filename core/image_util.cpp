// Small image conversions shared by calibration and measurement.
#include "core/image_util.h"

#include <opencv2/imgproc.hpp>

namespace hotgauge {

void toGrey(const cv::Mat& image, cv::Mat& grey) {
    if (image.channels() == 3) {
        cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
    } else if (image.channels() == 4) {
        cv::cvtColor(image, grey, cv::COLOR_BGRA2GRAY);
    } else {
        grey = image;
    }
}

}  // namespace hotgauge
