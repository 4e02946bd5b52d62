// The measurement engine as a config asks for it: the config's measurement options, the edge
// model it names (measurement.srf_model_file) and the station's calibration. The one way every
// caller builds it (hotgauge measure and evaluate, hotgauged at start and on reload).
#pragma once

#include <memory>
#include <string>

#include "config/config.h"
#include "core/calibration.h"
#include "core/error.h"
#include "core/measure/measure.h"

namespace hotgauge::cli {

struct EngineResult {
    std::shared_ptr<const measure::MeasurementEngine> engine;  // null when it could not be built
    // Then why, naming the file: Config when the model file the config names is not there, Data
    // when it is unreadable.
    Error error;
};

[[nodiscard]] EngineResult makeEngine(const config::Config& config,
                                      const calib::StationCalibration& calibration);

}  // namespace hotgauge::cli
