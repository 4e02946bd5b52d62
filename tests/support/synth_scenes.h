// Scene settings the synthetic-camera tests share.
#pragma once

#include "core/scene_spec.h"

namespace hotgauge::testsupport {

// Only the bar's own radiometry: no scale texture, floor glow, rollers or steam, no sensor noise,
// 16-bit output — so a difference from an analytic silhouette is the renderer's or the model's.
inline void keepOnlyTheBar(SceneSpec& s) {
    s.bar.scaleContrast = 0;
    s.floor.glow = 0;
    s.floor.rollerWidthMm = 0;
    s.steam.blobsPerFrame = 0;
    s.sensor.fullWellElectrons = 0;
    s.sensor.readNoiseFraction = 0;
    s.sensor.bitDepth = 16;
}

}  // namespace hotgauge::testsupport
