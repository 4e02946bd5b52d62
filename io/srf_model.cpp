// Structured forest model file -> edge-map detector, with OpenCV's exceptions caught here.
#include "io/srf_model.h"

#include <filesystem>
#include <opencv2/ximgproc/structured_edge_detection.hpp>

namespace hotgauge::io {

std::optional<Error> loadStructuredForest(const std::string& path,
                                          std::shared_ptr<const measure::EdgeMapDetector>& out) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec))
        // Something else in its place (a folder) is there but unusable.
        return Error{std::filesystem::exists(path, ec) ? ErrorKind::Data : ErrorKind::NoInput,
                     path + ": no such model file"};
    const auto notAModel = [&path](const std::string& why) {
        return Error{ErrorKind::Data, path + ": not a structured edge detection model" + why};
    };
    try {
        // OpenCV's loader checks nothing and divides by the tree count: a file that is not a
        // trained forest would crash the process, so look at its structure first.
        cv::FileStorage fs(path, cv::FileStorage::READ);
        if (!fs.isOpened()) return notAModel(" (not an OpenCV YAML/XML file)");
        const cv::FileNode options = fs["options"];
        if (!options.isMap() || static_cast<int>(options["numberOfTrees"]) <= 0 ||
            static_cast<int>(options["patchSize"]) <= 0 || static_cast<int>(options["stride"]) <= 0)
            return notAModel(" (no options with trees, patch size, stride)");
        for (const char* node : {"childs", "featureIds", "thresholds", "edgeBoundaries", "edgeBins"}) {
            if (fs[node].empty() || fs[node].size() == 0)
                return notAModel(std::string(" (no '") + node + "')");
        }
        fs.release();
        cv::Ptr<cv::ximgproc::StructuredEdgeDetection> forest =
            cv::ximgproc::createStructuredEdgeDetection(path);
        if (!forest) return notAModel("");
        out = measure::makeStructuredForestDetector(forest);
    } catch (const cv::Exception& e) {
        return notAModel(" (" + e.msg + ")");
    }
    return {};
}

std::optional<Error> configureEdgeMap(const std::string& path, measure::MeasureOptions& options) {
    options.edgeMap.reset();
    if (path.empty()) return {};
    std::shared_ptr<const measure::EdgeMapDetector> d;
    if (std::optional<Error> err = loadStructuredForest(path, d)) {
        // A file the config names that is not there is the config's to fix (a restart cannot cure it).
        const ErrorKind kind = err->kind == ErrorKind::NoInput ? ErrorKind::Config : err->kind;
        return Error{kind, "measurement.srf_model_file: " + err->text};
    }
    options.edgeMap = std::move(d);
    return {};
}

}  // namespace hotgauge::io
