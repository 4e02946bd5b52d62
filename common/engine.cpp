// The engine from a config and a calibration.
#include "common/engine.h"

#include "io/srf_model.h"

namespace hotgauge::cli {

EngineResult makeEngine(const config::Config& config, const calib::StationCalibration& calibration) {
    EngineResult r;
    measure::MeasureOptions options = config::measureOptions(config);
    if (std::optional<Error> err = io::configureEdgeMap(config.measurement.srfModelFile, options)) {
        r.error = std::move(*err);
        return r;
    }
    r.engine = std::make_shared<const measure::MeasurementEngine>(calibration, options);
    return r;
}

}  // namespace hotgauge::cli
