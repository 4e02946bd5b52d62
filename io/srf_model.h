// Loading the structured random forest model for the paper's edge detector (a .yml.gz file
// trained with OpenCV's ximgproc; not shipped: configure measurement.srf_model_file).
#pragma once

#include <memory>
#include <string>

#include "core/measure/edge_map.h"

namespace hotgauge::io {

// Returns "" and fills `out`, or a message naming the file and what is wrong with it.
[[nodiscard]] std::string loadStructuredForest(const std::string& path,
                                               std::shared_ptr<const measure::EdgeMapDetector>& out);

}  // namespace hotgauge::io
