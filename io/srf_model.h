// Loading the structured random forest model for the paper's edge detector (a .yml.gz file
// trained with OpenCV's ximgproc; not shipped: configure measurement.srf_model_file).
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "core/error.h"
#include "core/measure/edge_map.h"
#include "core/measure/measure.h"

namespace hotgauge::io {

// Fills `out`, or returns what is wrong with the file, naming it: NoInput when nothing is at
// `path`, Data when something is but it is not a trained forest.
[[nodiscard]] std::optional<Error> loadStructuredForest(const std::string& path,
                                                        std::shared_ptr<const measure::EdgeMapDetector>& out);

// The engine's edge-map detector from `measurement.srf_model_file`: `path` empty leaves
// options.edgeMap null (the default, model-fitted edge locator); otherwise the forest is loaded
// into it. Returns nothing or the loader's error naming the key and the file (a start-up error):
// Config when the file is not there (the config names it), Data when it is not a model.
[[nodiscard]] std::optional<Error> configureEdgeMap(const std::string& path,
                                                    measure::MeasureOptions& options);

}  // namespace hotgauge::io
