// Shared by tests/core/test_measure_synth.cpp and bench/bench_accuracy.cpp: render a synthetic
// station in memory, calibrate it from its rendered shots, measure frame pairs and compare every
// pair with the scene's truth (converted into the calibrated world frame).
#pragma once

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/calibration.h"
#include "core/calibration_shots.h"
#include "core/measure/measure.h"
#include "core/synth/rendered_calibration.h"
#include "core/synth/renderer.h"
#include "core/synth/scene.h"

namespace hotgauge::measuretest {

// One geometry of the sweep: a scene, how many pairs to measure, and whether its pairs with a
// bar are expected to be valid (false for the degenerate baseline along the bar).
struct Geometry {
    std::string name;
    SceneSpec spec;
    int pairs = 10;
    bool expectValid = true;
};

struct GeometryResult {
    std::string name;
    std::string error;  // calibration failed (no pairs measured)
    int pairs = 0;
    int withBar = 0;  // pairs whose measuring section is in view (truth)
    int valid = 0;
    int validWithBar = 0;
    int validWithoutBar = 0;      // must stay 0
    double rmsMm = 0, maxMm = 0;  // true diameter error over valid pairs with a bar
    double planarRmsMm = 0;       // the paper's planar method, same pairs where it gave a number
    int planarNaN = 0;            // valid pairs with a bar whose planar diameter is NaN (registration failed)
    double heightMaxMm = 0;
    double heightRmsMm = 0;
    // The reported uncertainties over the same pairs (root mean square, to compare with the RMS
    // errors), and the pairs whose diameter error is within 3 of their own sigma.
    double sigmaMm = 0, heightSigmaMm = 0;
    int within3Sigma = 0;
    double measureMs = 0;  // mean wall time of one measure() call
    double calibrationS = 0, totalS = 0;
    std::map<std::string, int> invalidReasons;  // of the pairs with a bar
    bool expectValid = true;
    [[nodiscard]] double validPercent() const { return withBar ? 100.0 * validWithBar / withBar : 0.0; }
    [[nodiscard]] double sigmaRatio() const { return rmsMm > 0 ? sigmaMm / rmsMm : std::nan(""); }
    [[nodiscard]] double heightSigmaRatio() const {
        return heightRmsMm > 0 ? heightSigmaMm / heightRmsMm : std::nan("");
    }
};

// A scene at reduced resolution: sizes and focal length scaled together so the geometry (field
// of view) is the default's; blur and edge windows stay in pixels.
inline SceneSpec scaledScene(double scale) {
    SceneSpec spec;
    for (SynthCameraSpec* c : {&spec.left, &spec.right}) {
        c->widthPx = static_cast<int>(std::lround(c->widthPx * scale));
        c->heightPx = static_cast<int>(std::lround(c->heightPx * scale));
        c->focalPx *= scale;
    }
    return spec;
}

// Intrinsics depend only on the camera's intrinsic spec and the sensor: geometries that share
// them share one calibration from rendered intrinsics shots (the slow part).
// Intrinsics calibrated from a camera's rendered views, by camera and sensor: calibrating them is
// ~80 % of a geometry's time, and many geometries share their cameras. Kept in memory and, when
// HOTGAUGE_TEST_INTRINSICS names a folder, on disk for the other processes of the run (ctest runs
// each case as its own process; tests/CMakeLists.txt empties the folder as each run starts). A
// value read back is bit for bit the one calibrated (%.17g).
class IntrinsicsCache {
  public:
    std::map<std::string, Intrinsics> byKey;
    std::string dir = [] {
        const char* d = std::getenv("HOTGAUGE_TEST_INTRINSICS");
        return std::string(d ? d : "");
    }();

    // By side too: a geometry given its cameras' intrinsics from here measures exactly as if it had
    // calibrated them itself (each camera's intrinsics come from its own views only).
    static std::string keyOf(Side side, const SynthCameraSpec& c, const SensorSpec& s) {
        char buf[512];
        std::snprintf(buf, sizeof buf,
                      "%s %d %d %.6f %.6f %.6f %.6g %.6g %.6g %.6g %.6g | %.4f %.4f %.4f %.6f %.4f %d",
                      sideName(side), c.widthPx, c.heightPx, c.focalPx, c.principalOffsetXPx,
                      c.principalOffsetYPx, c.k1, c.k2, c.p1, c.p2, c.k3, s.blurSigmaPx, s.exposureGain,
                      s.fullWellElectrons, s.readNoiseFraction, s.gamma, s.bitDepth);
        return buf;
    }
    std::optional<Intrinsics> find(const std::string& key) {
        if (auto it = byKey.find(key); it != byKey.end()) return it->second;
        if (dir.empty()) return std::nullopt;
        std::ifstream in(fileOf(key));
        std::string storedKey;
        Intrinsics i;
        if (!std::getline(in, storedKey) || storedKey != key) return std::nullopt;
        std::string numbers;
        std::getline(in, numbers);
        if (std::sscanf(numbers.c_str(), "%lf %lf %lf %lf %lf %lf %lf %lf %lf %d %d", &i.fxPx, &i.fyPx,
                        &i.cxPx, &i.cyPx, &i.k1, &i.k2, &i.p1, &i.p2, &i.k3, &i.imageSize.width,
                        &i.imageSize.height) != 11)
            return std::nullopt;
        return byKey[key] = i;
    }
    void store(const std::string& key, const Intrinsics& i) {
        byKey[key] = i;
        if (dir.empty()) return;
        std::filesystem::create_directories(dir);
        // Written aside and renamed: a process reading it sees all of it or nothing.
        const std::string path = fileOf(key), aside = path + "." + std::to_string(::getpid());
        {
            std::ofstream out(aside);
            char numbers[512];
            std::snprintf(numbers, sizeof numbers,
                          "%.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %d %d", i.fxPx, i.fyPx,
                          i.cxPx, i.cyPx, i.k1, i.k2, i.p1, i.p2, i.k3, i.imageSize.width,
                          i.imageSize.height);
            out << key << "\n" << numbers << "\n";
        }
        std::filesystem::rename(aside, path);
    }

  private:
    std::string fileOf(const std::string& key) const {
        char name[32];
        std::snprintf(name, sizeof name, "%016zx.txt", std::hash<std::string>{}(key));
        return dir + "/" + name;
    }
};

inline calib::ShotCalibration calibrateRendered(const SceneSpec& spec, synth::Renderer& renderer,
                                                IntrinsicsCache* cache) {
    std::optional<Intrinsics> given[2];
    std::string keys[2];
    for (Side s : {Side::Left, Side::Right}) {
        const size_t k = static_cast<size_t>(sideIndex(s));
        keys[k] = IntrinsicsCache::keyOf(s, s == Side::Left ? spec.left : spec.right, spec.sensor);
        if (cache) given[k] = cache->find(keys[k]);
    }
    calib::ShotCalibration sc = synth::calibrateRenderedStation(renderer, given);
    if (sc.ok() && cache)
        for (Side s : {Side::Left, Side::Right})
            if (!given[sideIndex(s)]) cache->store(keys[sideIndex(s)], sc.calibration.camera(s).intrinsics);
    return sc;
}

struct PairOutcome {
    bool truthPresent = false;
    double truthDiameterMm = 0, truthHeightMm = 0;
    measure::Measurement m;
    double ms = 0;
};

// Calibrates, then measures g.pairs pairs (left frame i with right frame i) against the truth.
// `perPair` (may be empty) sees every pair, e.g. to print it.
template <class PerPair>
GeometryResult runGeometry(const Geometry& g, const measure::MeasureOptions& options, IntrinsicsCache* cache,
                           PerPair&& perPair) {
    GeometryResult r;
    r.name = g.name;
    r.expectValid = g.expectValid;
    const auto t0 = std::chrono::steady_clock::now();
    SceneSpec spec = g.spec;
    spec.timing.frames = std::max(spec.timing.frames, g.pairs);
    spec.timing.dropProbability = 0.0;
    synth::Renderer renderer(spec);
    const calib::ShotCalibration sc = calibrateRendered(spec, renderer, cache);
    const auto t1 = std::chrono::steady_clock::now();
    r.calibrationS = std::chrono::duration<double>(t1 - t0).count();
    if (!sc.ok()) {
        r.error = sc.error;
        r.totalS = r.calibrationS;
        return r;
    }
    const measure::MeasurementEngine engine(sc.calibration, options);
    // Truth (scene world) -> the calibrated world (the low board's frame, z up from its surface).
    const Pose lowToSynth = synth::trueBoardToWorld(spec, false);
    const Pose synthToCal = calib::lowBoardToWorld().compose(lowToSynth.inverse());
    const CameraModel leftCam = renderer.camera(Side::Left);
    const auto left = synth::frameSchedule(spec, Side::Left);
    const auto right = synth::frameSchedule(spec, Side::Right);
    measure::TrackState track;
    double se = 0, sep = 0, msSum = 0, seh = 0, ss = 0, ssh = 0;
    for (int i = 0; i < g.pairs && i < static_cast<int>(std::min(left.size(), right.size())); ++i) {
        const cv::Mat lf = renderer.frame(Side::Left, left[static_cast<size_t>(i)]);
        const cv::Mat rf = renderer.frame(Side::Right, right[static_cast<size_t>(i)]);
        const synth::Truth t = synth::truthAt(spec, left[static_cast<size_t>(i)].exposureS, leftCam);
        PairOutcome o;
        o.truthPresent = t.present;
        o.truthDiameterMm = t.diameterMm;
        o.truthHeightMm = synthToCal.toCamera(t.axisPointMm)[2] + sc.calibration.plantDatumMm();
        const auto a = std::chrono::steady_clock::now();
        o.m = engine.measure(lf, rf, track);
        o.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - a).count();
        msSum += o.ms;
        ++r.pairs;
        r.withBar += t.present;
        r.valid += o.m.valid;
        if (o.m.valid && !t.present) ++r.validWithoutBar;
        if (t.present && !o.m.valid) ++r.invalidReasons[o.m.invalidReason.str()];
        if (o.m.valid && t.present) {
            ++r.validWithBar;
            const double e = o.m.diameterMm - t.diameterMm, ep = o.m.diameterPlanarMm - t.diameterMm;
            se += e * e;
            if (std::isfinite(ep))
                sep += ep * ep;
            else
                ++r.planarNaN;
            r.maxMm = std::max(r.maxMm, std::abs(e));
            const double eh = o.m.heightMm - o.truthHeightMm;
            r.heightMaxMm = std::max(r.heightMaxMm, std::abs(eh));
            seh += eh * eh;
            ss += o.m.diameterSigmaMm * o.m.diameterSigmaMm;
            ssh += o.m.heightSigmaMm * o.m.heightSigmaMm;
            r.within3Sigma += std::abs(e) <= 3.0 * o.m.diameterSigmaMm;
        }
        perPair(i, o);
    }
    if (r.validWithBar) {
        r.rmsMm = std::sqrt(se / r.validWithBar);
        r.heightRmsMm = std::sqrt(seh / r.validWithBar);
        r.sigmaMm = std::sqrt(ss / r.validWithBar);
        r.heightSigmaMm = std::sqrt(ssh / r.validWithBar);
        r.planarRmsMm =
            r.validWithBar > r.planarNaN ? std::sqrt(sep / (r.validWithBar - r.planarNaN)) : std::nan("");
    }
    if (r.pairs) r.measureMs = msSum / r.pairs;
    r.totalS = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return r;
}

inline GeometryResult runGeometry(const Geometry& g, const measure::MeasureOptions& options,
                                  IntrinsicsCache* cache) {
    return runGeometry(g, options, cache, [](int, const PairOutcome&) {});
}

}  // namespace hotgauge::measuretest
