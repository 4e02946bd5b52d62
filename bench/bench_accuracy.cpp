// Accuracy sweep of the measurement engine over station geometries and radiometry: each scene is
// rendered in memory, calibrated from its rendered shots, and measured pair by pair against the
// synthetic truth. Prints one row per geometry and the targets beside the totals.
//
//   bench_accuracy [--uncertainty] [--quick] [--pairs N] [--only SUBSTRING] [--verbose] [--thin-fits-blur]
//
// --uncertainty: the Monte Carlo of the reported sigmas (uncertaintySweep, 40 pairs each unless
// --pairs): per geometry the reported sigma against the observed RMS error.
// --thin-fits-blur: bars fitted whole take the blur their profiles agree on
// (ProfileOptions::thinBarFitsBlur) instead of the configured lens blur.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "tests/core/measure_synth_harness.h"

using namespace hotgauge;
using measuretest::Geometry;

namespace {

// The cameras 2.5 m apart, 5 m up, their baseline `deg` from the bar's axis (world y): 90 is the
// default station, across the bar.
void baselineFromBar(SceneSpec& s, double deg) {
    const double a = deg * CV_PI / 180.0;
    s.left.positionXMm = -1250 * std::sin(a), s.left.positionYMm = -1250 * std::cos(a);
    s.right.positionXMm = 1250 * std::sin(a), s.right.positionYMm = 1250 * std::cos(a);
    s.left.positionZMm = s.right.positionZMm = 5000;
}

// Both cameras 1920 x 1080 with the field of view of the default's.
void fullHd(SceneSpec& s) {
    for (SynthCameraSpec* c : {&s.left, &s.right}) c->widthPx = 1920, c->heightPx = 1080, c->focalPx = 1420;
}

std::vector<Geometry> sweep(int pairs) {
    std::vector<Geometry> g;
    auto add = [&](const std::string& name, auto&& edit, bool expectValid = true, int n = -1) {
        Geometry x;
        x.name = name;
        edit(x.spec);
        x.pairs = n > 0 ? n : pairs;
        x.expectValid = expectValid;
        g.push_back(x);
    };
    auto place = [](SynthCameraSpec& c, double x, double y, double z) {
        c.positionXMm = x, c.positionYMm = y, c.positionZMm = z;
    };
    add("across (default)", [](SceneSpec&) {});
    add(
        "along the bar (degenerate)",
        [&](SceneSpec& s) { place(s.left, 0, -1250, 5000), place(s.right, 0, 1250, 5000); }, false);
    for (const double deg : {5.0, 10.0, 20.0, 30.0})
        add("baseline " + std::to_string(static_cast<int>(deg)) + " deg from the bar",
            [&](SceneSpec& s) { baselineFromBar(s, deg); });
    add("diagonal 45 deg",
        [&](SceneSpec& s) { place(s.left, -884, -884, 5000), place(s.right, 884, 884, 5000); });
    add("0 / 25 deg off vertical, z 4.5 / 5.2 m",
        [&](SceneSpec& s) { place(s.left, 0, 0, 4500), place(s.right, 2300, 0, 5200); });
    add("15 / 20 deg, z 4.7 / 5.4 m, offset y",
        [&](SceneSpec& s) { place(s.left, -1200, 300, 4700), place(s.right, 1800, -250, 5400); });
    add("bar axis z 100 (near low board)", [](SceneSpec& s) { s.bar.heightMm = 100; });
    add("bar axis z 480 (near high board)", [](SceneSpec& s) { s.bar.heightMm = 480; });
    add("bar yaw 30 deg", [](SceneSpec& s) { s.bar.yawDeg = 30; });
    add("image yaw 40 deg (camera roll)", [](SceneSpec& s) { s.left.rollDeg = 40, s.right.rollDeg = 40; });
    add("diameter 20 mm", [](SceneSpec& s) { s.bar.diameterMm = 20; });
    add("diameter 60 mm", [](SceneSpec& s) { s.bar.diameterMm = 60; });
    add("diameter 250 mm", [](SceneSpec& s) { s.bar.diameterMm = 250; });
    add("1920x1080 (f 1420)", fullHd);
    add("1920x1080, diameter 20 mm", [](SceneSpec& s) { fullHd(s), s.bar.diameterMm = 20; });
    add("blur 0.7 px", [](SceneSpec& s) { s.sensor.blurSigmaPx = 0.7; });
    add("blur 1.5 px", [](SceneSpec& s) { s.sensor.blurSigmaPx = 1.5; });
    add("noise x4 (2500 e-, read 1 %)",
        [](SceneSpec& s) { s.sensor.fullWellElectrons = 2500, s.sensor.readNoiseFraction = 0.01; });
    add("limb darkening 0.6", [](SceneSpec& s) { s.bar.limbDarkening = 0.6; });
    add("partly saturated (gain 1.5)", [](SceneSpec& s) { s.sensor.exposureGain = 1.5; });
    add("steam (3 blobs)", [](SceneSpec& s) { s.steam.blobsPerFrame = 3; });
    add(
        "head entering (3 m/s)", [](SceneSpec& s) { s.bar.headStartMm = -700, s.bar.speedMmPerS = 3000; },
        true, std::max(pairs, 16));
    add("no bar", [](SceneSpec& s) { s.bar.absentFraction = 1.0; });
    return g;
}

// The uncertainty's Monte Carlo: the bar moves between pairs (15 mm across, 10 mm up; the pairs
// half a second apart, the jitter's correlation time), so that each pair sees the edges at new
// pixel phases and the errors the pixel grid makes are drawn afresh, as on a mill.
std::vector<Geometry> uncertaintySweep(int pairs) {
    std::vector<Geometry> g;
    auto add = [&](const std::string& name, auto&& edit, bool expectValid = true) {
        Geometry x;
        x.name = name;
        x.spec.bar.lateralJitterMm = 15.0;
        x.spec.bar.heightJitterMm = 10.0;
        x.spec.timing.fps = 2.0;
        // Both exposures at once: with the right one 4 ms late the bar moves up to 0.8 mm between
        // them (15 mm at 0.5 s), an error of the pairing the uncertainty does not model.
        x.spec.timing.rightOffsetMs = 0.0;
        x.spec.timing.rightDriftPpm = 0.0;
        edit(x.spec);
        x.pairs = pairs;
        x.expectValid = expectValid;
        g.push_back(x);
    };
    add(
        "baseline 0 deg (along the bar)", [](SceneSpec& s) { baselineFromBar(s, 0); }, false);
    add(
        "baseline along, 35 mm off, 1080p, 120 mm",
        [&](SceneSpec& s) {
            baselineFromBar(s, 0), fullHd(s);
            s.left.positionXMm = -17.5, s.right.positionXMm = 17.5;
            s.bar.diameterMm = 120;
        },
        false);
    for (const double deg : {5.0, 10.0, 20.0, 30.0, 45.0, 90.0})
        add("baseline " + std::to_string(static_cast<int>(deg)) + " deg",
            [&](SceneSpec& s) { baselineFromBar(s, deg); });
    add("thin: diameter 20 mm", [](SceneSpec& s) { s.bar.diameterMm = 20; });
    add("thin: 1080p, diameter 20 mm", [](SceneSpec& s) { fullHd(s), s.bar.diameterMm = 20; });
    add("blur 1.5 px", [](SceneSpec& s) { s.sensor.blurSigmaPx = 1.5; });
    add("noise x4",
        [](SceneSpec& s) { s.sensor.fullWellElectrons = 2500, s.sensor.readNoiseFraction = 0.01; });
    add("partly saturated (gain 1.5)", [](SceneSpec& s) { s.sensor.exposureGain = 1.5; });
    add("bar axis z 100", [](SceneSpec& s) { s.bar.heightMm = 100; });
    add("bar axis z 480", [](SceneSpec& s) { s.bar.heightMm = 480; });
    return g;
}

bool quickSubset(const std::string& name) {
    for (const char* k :
         {"across", "along", "diagonal", "diameter 20 mm", "saturated", "steam", "head", "no bar"})
        if (name.rfind(k, 0) == 0) return true;
    return false;
}

// The totals of a sweep, against the issues' targets.
struct Totals {
    double se = 0, maxAll = 0, heightAll = 0;
    int withBar = 0, validWithBar = 0, validNoBar = 0, degenerateValid = 0, degeneratePairs = 0;
    int validAll = 0, within3SigmaAll = 0;  // every valid pair with a bar, degenerate geometries too
    std::vector<std::string> ratiosMissed;  // geometries whose sigma / RMS is outside 0.7-1.4
    std::vector<std::string> notes;

    void add(const Geometry& g, const measuretest::GeometryResult& r) {
        for (const auto& [why, count] : r.invalidReasons)
            if (g.expectValid) notes.push_back(g.name + ": " + std::to_string(count) + " x " + why);
        validNoBar += r.validWithoutBar;
        validAll += r.validWithBar;
        within3SigmaAll += r.within3Sigma;
        const double ratio = r.sigmaRatio();
        if (r.validWithBar >= 5 && !(ratio >= 0.7 && ratio <= 1.4)) ratiosMissed.push_back(g.name);
        if (!g.expectValid) {
            degeneratePairs += r.withBar;
            degenerateValid += r.valid;
            return;
        }
        withBar += r.withBar;
        validWithBar += r.validWithBar;
        se += r.rmsMm * r.rmsMm * r.validWithBar;
        maxAll = std::max(maxAll, r.maxMm);
        heightAll = std::max(heightAll, r.heightMaxMm);
    }
};

const char* verdict(bool ok) { return ok ? "ok" : "MISSED"; }

void printAccuracyTargets(const Totals& t) {
    const double rms = t.validWithBar ? std::sqrt(t.se / t.validWithBar) : 0.0;
    const double pct = t.withBar ? 100.0 * t.validWithBar / t.withBar : 0.0;
    std::printf("\nTargets (all geometries except the degenerate one, %d valid pairs with a bar):\n",
                t.validWithBar);
    std::printf("  diameter error RMS     %8.3f mm   target <= 0.2 mm   %s\n", rms, verdict(rms <= 0.2));
    std::printf("  diameter error max     %8.3f mm   target <= 0.6 mm   %s\n", t.maxAll,
                verdict(t.maxAll <= 0.6));
    std::printf("  pairs with a bar valid %8.1f %%    target >= 95 %%     %s\n", pct, verdict(pct >= 95.0));
    std::printf("  valid without a bar    %8d      target 0          %s\n", t.validNoBar,
                verdict(t.validNoBar == 0));
    std::printf("  along the bar valid    %8d/%d    target 0          %s\n", t.degenerateValid,
                t.degeneratePairs, verdict(t.degenerateValid == 0));
    std::printf("  height error max       %8.3f mm   target <= 2 mm     %s\n", t.heightAll,
                verdict(t.heightAll <= 2.0));
}

void printUncertaintyTargets(const Totals& t) {
    const double pct = t.withBar ? 100.0 * t.validWithBar / t.withBar : 0.0;
    const double in3 = t.validAll ? 100.0 * t.within3SigmaAll / t.validAll : 0.0;
    std::printf("\nTargets (sigma = root mean square of the reported sigmas; ratio = sigma / RMS error):\n");
    std::printf("  geometries with sigma/RMS outside 0.7-1.4  %zu   target 0   %s\n", t.ratiosMissed.size(),
                verdict(t.ratiosMissed.empty()));
    for (const std::string& name : t.ratiosMissed) std::printf("    %s\n", name.c_str());
    std::printf("  valid pairs with |error| <= 3 sigma  %6.1f %% of %d   target >= 99 %%   %s\n", in3,
                t.validAll, verdict(in3 >= 99.0));
    std::printf("  non-degenerate pairs with a bar valid %6.1f %%   target >= 95 %%   %s\n", pct,
                verdict(pct >= 95.0));
    std::printf("  valid without a bar    %d      target 0   %s\n", t.validNoBar, verdict(t.validNoBar == 0));
}

void printPair(int i, const measuretest::PairOutcome& o) {
    std::printf(
        "    pair %2d: truth %s %.3f z %.2f | %s d %.3f planar %.3f z %.2f qr %.1f prof %d "
        "sens %.2f res %.3f sigma %.3f hsigma %.3f %s\n",
        i, o.truthPresent ? "bar" : "none", o.truthDiameterMm, o.truthHeightMm,
        o.m.valid ? "valid" : "INVALID", o.m.diameterMm, o.m.diameterPlanarMm, o.m.heightMm, o.m.qr,
        o.m.profiles, o.m.radiusSensitivity, o.m.residualMm, o.m.diameterSigmaMm, o.m.heightSigmaMm,
        o.m.invalidReason.c_str());
}

void printRow(const measuretest::GeometryResult& r) {
    std::printf(
        "%-42s %5d %4d %6.0f%% %8.3f %8.3f %8.3f %6.2f %5.0f%% %+9.3f %8.3f %8.3f %6.2f %8.1f %6.1f\n",
        r.name.c_str(), r.pairs, r.withBar, r.validPercent(), r.rmsMm, r.maxMm, r.sigmaMm, r.sigmaRatio(),
        r.validWithBar ? 100.0 * r.within3Sigma / r.validWithBar : 0.0, r.planarRmsMm, r.heightMaxMm,
        r.heightRmsMm, r.heightSigmaRatio(), r.measureMs, r.totalS);
    std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
    bool quick = false, verbose = false, uncertainty = false;
    int pairs = -1;
    std::string only;
    bool thinFitsBlur = false;
    for (int i = 1; i < argc; ++i) {
        if (!std::strcmp(argv[i], "--quick"))
            quick = true;
        else if (!std::strcmp(argv[i], "--verbose"))
            verbose = true;
        else if (!std::strcmp(argv[i], "--uncertainty"))
            uncertainty = true;
        else if (!std::strcmp(argv[i], "--pairs") && i + 1 < argc)
            pairs = std::atoi(argv[++i]);
        else if (!std::strcmp(argv[i], "--only") && i + 1 < argc)
            only = argv[++i];
        else if (!std::strcmp(argv[i], "--thin-fits-blur"))
            thinFitsBlur = true;
        else {
            std::fprintf(stderr,
                         "usage: bench_accuracy [--uncertainty] [--quick] [--pairs N] [--only SUBSTRING] "
                         "[--verbose] [--thin-fits-blur]\n");
            return 64;
        }
    }
    if (pairs <= 0) pairs = uncertainty ? 40 : 10;
    if (quick) pairs = std::min(pairs, 3);
    measure::MeasureOptions options;
    options.profiles.thinBarFitsBlur = thinFitsBlur;
    measuretest::IntrinsicsCache cache;
    std::printf("%-42s %5s %4s %7s %8s %8s %8s %6s %6s %9s %8s %8s %6s %8s %6s\n", "geometry", "pairs", "bar",
                "valid%", "RMS mm", "max mm", "sigma mm", "ratio", "in 3s", "planar mm", "h max", "h RMS",
                "ratio", "ms/pair", "s");
    Totals totals;
    for (const Geometry& g : uncertainty ? uncertaintySweep(pairs) : sweep(pairs)) {
        if (quick && !uncertainty && !quickSubset(g.name)) continue;
        if (!only.empty() && g.name.find(only) == std::string::npos) continue;
        const measuretest::GeometryResult r =
            measuretest::runGeometry(g, options, &cache, [&](int i, const measuretest::PairOutcome& o) {
                if (verbose) printPair(i, o);
            });
        if (!r.error.empty()) {
            std::printf("%-42s calibration failed: %s\n", g.name.c_str(), r.error.c_str());
            totals.notes.push_back(g.name + ": calibration failed");
            continue;
        }
        printRow(r);
        totals.add(g, r);
    }
    if (uncertainty)
        printUncertaintyTargets(totals);
    else
        printAccuracyTargets(totals);
    if (!totals.notes.empty()) {
        std::printf("\nInvalid pairs with a bar:\n");
        for (const auto& n : totals.notes) std::printf("  %s\n", n.c_str());
    }
    return 0;
}
