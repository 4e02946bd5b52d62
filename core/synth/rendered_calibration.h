// The calibration of the synthetic station from its own rendered shots, as `hotgauge calibrate`
// would compute it from the shots folder `hotgauge synth` writes (the daemon's synthetic mode
// uses it at start; tests and benches share it).
#pragma once

#include <optional>

#include "core/calibration_shots.h"
#include "core/synth/renderer.h"

namespace hotgauge::synth {

// given[k]: intrinsics already known for camera k (its intrinsics shots are then not rendered:
// the slow part). Renders through `renderer`, whose spec is the scene's.
[[nodiscard]] calib::ShotCalibration calibrateRenderedStation(
    Renderer& renderer, const std::optional<Intrinsics> given[2] = nullptr);

}  // namespace hotgauge::synth
