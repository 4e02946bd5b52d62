// The engine from a config and a calibration.
#include "common/engine.h"

#include <filesystem>

#include "common/exit_codes.h"
#include "io/srf_model.h"

namespace hotgauge::cli {

EngineResult makeEngine(const config::Config& config, const calib::StationCalibration& calibration) {
    EngineResult r;
    measure::MeasureOptions options = config::measureOptions(config);
    if (std::string err = io::configureEdgeMap(config.measurement.srfModelFile, options); !err.empty()) {
        std::error_code ec;
        r.exitCode =
            std::filesystem::exists(config.measurement.srfModelFile, ec) ? kExitDataErr : kExitConfig;
        r.error = std::move(err);
        return r;
    }
    r.engine = std::make_shared<const measure::MeasurementEngine>(calibration, options);
    return r;
}

}  // namespace hotgauge::cli
