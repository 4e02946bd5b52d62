// Structured forest model file -> edge-map detector, with OpenCV's exceptions caught here.
#include "io/srf_model.h"

#include <filesystem>
#include <opencv2/ximgproc/structured_edge_detection.hpp>

namespace hotgauge::io {

std::string loadStructuredForest(const std::string& path,
                                 std::shared_ptr<const measure::EdgeMapDetector>& out) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) return path + ": no such model file";
    try {
        // OpenCV's loader checks nothing and divides by the tree count: a file that is not a
        // trained forest would crash the process, so look at its structure first.
        cv::FileStorage fs(path, cv::FileStorage::READ);
        if (!fs.isOpened())
            return path + ": not a structured edge detection model (not an OpenCV YAML/XML file)";
        const cv::FileNode options = fs["options"];
        if (!options.isMap() || static_cast<int>(options["numberOfTrees"]) <= 0 ||
            static_cast<int>(options["patchSize"]) <= 0 || static_cast<int>(options["stride"]) <= 0)
            return path +
                   ": not a structured edge detection model (no options with trees, patch size, stride)";
        for (const char* node : {"childs", "featureIds", "thresholds", "edgeBoundaries", "edgeBins"}) {
            if (fs[node].empty() || fs[node].size() == 0)
                return path + ": not a structured edge detection model (no '" + node + "')";
        }
        fs.release();
        cv::Ptr<cv::ximgproc::StructuredEdgeDetection> forest =
            cv::ximgproc::createStructuredEdgeDetection(path);
        if (!forest) return path + ": not a structured edge detection model";
        out = measure::makeStructuredForestDetector(forest);
    } catch (const cv::Exception& e) {
        return path + ": not a structured edge detection model (" + e.msg + ")";
    }
    return {};
}

std::string configureEdgeMap(const std::string& path, measure::MeasureOptions& options) {
    options.edgeMap.reset();
    if (path.empty()) return {};
    std::shared_ptr<const measure::EdgeMapDetector> d;
    if (std::string err = loadStructuredForest(path, d); !err.empty())
        return "measurement.srf_model_file: " + err;
    options.edgeMap = std::move(d);
    return {};
}

}  // namespace hotgauge::io
