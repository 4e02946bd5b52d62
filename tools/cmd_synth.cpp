// `hotgauge synth`: renders the calibration shots and a dual-camera recording with ground truth.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <opencv2/core.hpp>
#include <optional>
#include <string>

#include "common/args.h"
#include "config/config.h"
#include "core/synth/renderer.h"
#include "core/synth/scene.h"
#include "io/recording.h"
#include "tools/commands.h"
#include "tools/progress.h"

namespace hotgauge::tools {

namespace {

struct SynthArgs {
    std::string outDir, configPath;
    std::int64_t frames = -1, seed = -1;
    int width = 0, height = 0;
    bool noShots = false, noRecording = false;
};

// What was written, for the summary.
struct SynthCounts {
    int intrinsicViews = 0, left = 0, right = 0, barPresent = 0;
};

ArgParser makeParser(SynthArgs& a) {
    ArgParser ap(
        "synth",
        "synth --out DIR [--config FILE] [--frames N] [--seed N] [--no-shots] [--no-recording] [--size WxH]",
        "Renders the synthetic measuring station: calibration shots and a dual-camera recording with\n"
        "ground truth (docs/formats.md). Writes DIR/shots/ (intrinsics/{left,right}/*.png,\n"
        "boards/{low,high}/{left,right}.png) and DIR/recording/ ({left,right}/NNNNNN.png,\n"
        "{left,right}_timestamps.csv, truth.csv).",
        "exit codes: 0 ok, 1 rendering failed, 64 bad command line, 73 cannot write output,\n"
        "            78 bad configuration");
    ap.text("--out", "DIR", &a.outDir, "output folder", true);
    ap.text("--config", "FILE", &a.configPath,
            "take the scene from the file's `synthetic` section (default: the built-in demo scene)");
    ap.integer("--frames", "N", &a.frames, "left frames to render (overrides timing.frame_count; 0 = none)",
               0, 1000000);
    ap.integer("--seed", "N", &a.seed, "random seed (overrides seed): the same seed gives the same files", 0,
               4294967295LL);
    ap.flag("--no-shots", &a.noShots, "do not render the calibration shots");
    ap.flag("--no-recording", &a.noRecording, "do not render the recording");
    ap.size(
        "--size", "WxH", &a.width, &a.height,
        "image size of both cameras; focal length and principal-point offsets scale with the width, so the "
        "field of view stays",
        16, 20000);
    return ap;
}

// The config's scene (or the built-in one) with the options over it.
std::optional<Error> sceneSpec(const ArgParser& ap, const SynthArgs& a, SceneSpec& spec) {
    if (!a.configPath.empty()) {
        const config::ConfigResult loaded = config::loadConfigFile(a.configPath);
        if (!loaded.ok()) return Error{ErrorKind::Config, loaded.error};
        spec = loaded.config->synthetic;
    }
    if (ap.given("--frames")) spec.timing.frames = static_cast<int>(a.frames);
    if (ap.given("--seed")) spec.seed = static_cast<std::uint64_t>(a.seed);
    if (ap.given("--size")) synth::resizeCameras(spec, a.width, a.height);
    return {};
}

std::optional<Error> writeShot(const std::string& path, const cv::Mat& image) {
    if (std::string err = io::writeImage(path, image); !err.empty())
        return Error{ErrorKind::CantCreate, std::move(err)};
    return {};
}

// The hand-held intrinsics views of both cameras, then the four board shots.
std::optional<Error> writeShots(const SceneSpec& spec, synth::Renderer& renderer, const std::string& shotsDir,
                                Progress& progress, SynthCounts& counts) {
    const int total = 2 * spec.calibration.intrinsicViews + 4;
    int done = 0;
    for (Side side : {Side::Left, Side::Right}) {
        const std::vector<cv::Mat> images = renderer.intrinsicShots(side);
        for (size_t k = 0; k < images.size(); ++k) {
            const std::string path = io::shotsIntrinsicsDir(shotsDir, side) + "/" +
                                     io::frameFileName(static_cast<std::int64_t>(k));
            if (std::optional<Error> err = writeShot(path, images[k])) return err;
            ++counts.intrinsicViews;
            progress.show("calibration shots", ++done, total);
        }
    }
    for (bool high : {false, true}) {
        for (Side side : {Side::Left, Side::Right}) {
            if (std::optional<Error> err =
                    writeShot(io::shotsBoardPath(shotsDir, high, side), renderer.boardShot(high, side)))
                return err;
            progress.show("calibration shots", ++done, total);
        }
    }
    return {};
}

std::optional<Error> writeFrame(io::RecordingWriter& writer, synth::Renderer& renderer, Side side,
                                const synth::FrameTime& f) {
    if (std::string err = writer.writeFrame(side, {f.index, f.monoNs}, renderer.frame(side, f)); !err.empty())
        return Error{ErrorKind::CantCreate, std::move(err)};
    return {};
}

// Both cameras' frames on their schedules (with their drops) and the left camera's ground truth.
std::optional<Error> writeRecording(const SceneSpec& spec, synth::Renderer& renderer,
                                    const std::string& recDir, Progress& progress, SynthCounts& counts) {
    io::RecordingWriter writer;
    if (std::string err = writer.open(recDir); !err.empty())
        return Error{ErrorKind::CantCreate, std::move(err)};
    const auto left = synth::frameSchedule(spec, Side::Left);
    const auto right = synth::frameSchedule(spec, Side::Right);
    const CameraModel leftCam = renderer.camera(Side::Left);
    std::vector<io::TruthRow> truth;
    size_t li = 0, ri = 0;
    // Frame by frame index, so a pair's two images are rendered together.
    for (int index = 0; index < spec.timing.frames; ++index) {
        if (li < left.size() && left[li].index == index) {
            const synth::FrameTime& f = left[li++];
            if (std::optional<Error> err = writeFrame(writer, renderer, Side::Left, f)) return err;
            const synth::Truth t = synth::truthAt(spec, f.exposureS, leftCam);
            truth.push_back({f.index, f.monoNs, t.diameterMm, t.axisPointMm[0], t.axisPointMm[1],
                             t.axisPointMm[2], t.present});
            counts.barPresent += t.present;
            ++counts.left;
        }
        if (ri < right.size() && right[ri].index == index) {
            if (std::optional<Error> err = writeFrame(writer, renderer, Side::Right, right[ri++])) return err;
            ++counts.right;
        }
        progress.show("recording frames", index + 1, spec.timing.frames);
    }
    if (std::string err = writer.finish(truth); !err.empty())
        return Error{ErrorKind::CantCreate, std::move(err)};
    return {};
}

// Everything asked for; the renderer's exceptions end here.
std::optional<Error> render(const SceneSpec& spec, const SynthArgs& a, SynthCounts& counts) {
    try {
        synth::Renderer renderer(spec);
        Progress progress("synth");
        if (!a.noShots)
            if (std::optional<Error> err = writeShots(spec, renderer, a.outDir + "/shots", progress, counts))
                return err;
        if (!a.noRecording)
            if (std::optional<Error> err =
                    writeRecording(spec, renderer, a.outDir + "/recording", progress, counts))
                return err;
    } catch (const std::exception& e) {  // cv::Exception among them
        return Error{ErrorKind::Failure, std::string("rendering failed: ") + e.what()};
    }
    return {};
}

void printSummary(const SceneSpec& spec, const SynthArgs& a, const SynthCounts& counts, double seconds) {
    std::printf("synth: %dx%d, seed %llu, %.1f s\n", spec.left.widthPx, spec.left.heightPx,
                static_cast<unsigned long long>(spec.seed), seconds);
    if (!a.noShots)
        std::printf("  shots:     %s/shots (%d intrinsic views, 4 board shots)\n", a.outDir.c_str(),
                    counts.intrinsicViews);
    if (!a.noRecording)
        std::printf(
            "  recording: %s/recording (%d left, %d right of %d frames; %d dropped; bar present in %d)\n",
            a.outDir.c_str(), counts.left, counts.right, spec.timing.frames,
            2 * spec.timing.frames - counts.left - counts.right, counts.barPresent);
}

}  // namespace

int runSynth(const std::vector<std::string>& args) {
    SynthArgs a;
    ArgParser ap = makeParser(a);
    if (const int rc = ap.parse(args); rc >= 0) return rc;
    SceneSpec spec;
    if (std::optional<Error> err = sceneSpec(ap, a, spec)) return ap.fail(*err);
    const auto t0 = std::chrono::steady_clock::now();
    SynthCounts counts;
    if (std::optional<Error> err = render(spec, a, counts)) return ap.fail(*err);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    printSummary(spec, a, counts, seconds);
    return kExitOk;
}

}  // namespace hotgauge::tools
