// `hotgauge synth`: renders the calibration shots and a dual-camera recording with ground truth.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <opencv2/core.hpp>
#include <string>

#include "common/args.h"
#include "config/config.h"
#include "core/synth/renderer.h"
#include "core/synth/scene.h"
#include "io/recording.h"
#include "tools/commands.h"
#include "tools/progress.h"

namespace hotgauge::tools {

namespace {}  // namespace

int runSynth(const std::vector<std::string>& args) {
    std::string outDir, configPath;
    std::int64_t frames = -1, seed = -1;
    int width = 0, height = 0;
    bool noShots = false, noRecording = false;
    ArgParser ap(
        "synth",
        "synth --out DIR [--config FILE] [--frames N] [--seed N] [--no-shots] [--no-recording] [--size WxH]",
        "Renders the synthetic measuring station: calibration shots and a dual-camera recording with\n"
        "ground truth (docs/formats.md). Writes DIR/shots/ (intrinsics/{left,right}/*.png,\n"
        "boards/{low,high}/{left,right}.png) and DIR/recording/ ({left,right}/NNNNNN.png,\n"
        "{left,right}_timestamps.csv, truth.csv).",
        "exit codes: 0 ok, 1 rendering failed, 64 bad command line, 73 cannot write output,\n"
        "            78 bad configuration");
    ap.text("--out", "DIR", &outDir, "output folder", true);
    ap.text("--config", "FILE", &configPath,
            "take the scene from the file's `synthetic` section (default: the built-in demo scene)");
    ap.integer("--frames", "N", &frames, "left frames to render (overrides timing.frame_count; 0 = none)", 0,
               1000000);
    ap.integer("--seed", "N", &seed, "random seed (overrides seed): the same seed gives the same files", 0,
               4294967295LL);
    ap.flag("--no-shots", &noShots, "do not render the calibration shots");
    ap.flag("--no-recording", &noRecording, "do not render the recording");
    ap.size(
        "--size", "WxH", &width, &height,
        "image size of both cameras; focal length and principal-point offsets scale with the width, so the "
        "field of view stays",
        16, 20000);
    if (const int rc = ap.parse(args); rc >= 0) return rc;
    const bool shots = !noShots, recording = !noRecording;

    SceneSpec spec;
    if (!configPath.empty()) {
        const config::ConfigResult loaded = config::loadConfigFile(configPath);
        if (!loaded.ok()) {
            std::fprintf(stderr, "hotgauge synth: %s\n", loaded.error.c_str());
            return kExitConfig;
        }
        spec = loaded.config->synthetic;
    }
    if (ap.given("--frames")) spec.timing.frames = static_cast<int>(frames);
    if (ap.given("--seed")) spec.seed = static_cast<std::uint64_t>(seed);
    if (ap.given("--size")) {
        synth::resizeCameras(spec, width, height);
    }

    const auto t0 = std::chrono::steady_clock::now();
    int intrinsicCount = 0, leftWritten = 0, rightWritten = 0, presentCount = 0;
    try {
        synth::Renderer renderer(spec);
        Progress progress("synth");
        if (shots) {
            const std::string shotsDir = outDir + "/shots";
            const int total = 2 * spec.calibration.intrinsicViews + 4;
            int done = 0;
            for (Side side : {Side::Left, Side::Right}) {
                const std::vector<Pose> poses = synth::intrinsicBoardPoses(spec, side);
                const std::vector<cv::Mat> images = renderer.intrinsicShots(side);
                for (size_t k = 0; k < images.size(); ++k) {
                    const std::string path = io::shotsIntrinsicsDir(shotsDir, side) + "/" +
                                             io::frameFileName(static_cast<std::int64_t>(k));
                    if (const std::string err = io::writeImage(path, images[k]); !err.empty()) {
                        std::fprintf(stderr, "hotgauge synth: %s\n", err.c_str());
                        return kExitCantCreat;
                    }
                    ++intrinsicCount;
                    progress.show("calibration shots", ++done, total);
                }
            }
            for (bool high : {false, true}) {
                for (Side side : {Side::Left, Side::Right}) {
                    const std::string path = io::shotsBoardPath(shotsDir, high, side);
                    if (const std::string err = io::writeImage(path, renderer.boardShot(high, side));
                        !err.empty()) {
                        std::fprintf(stderr, "hotgauge synth: %s\n", err.c_str());
                        return kExitCantCreat;
                    }
                    progress.show("calibration shots", ++done, total);
                }
            }
        }
        if (recording) {
            io::RecordingWriter writer;
            const std::string recDir = outDir + "/recording";
            if (const std::string err = writer.open(recDir); !err.empty()) {
                std::fprintf(stderr, "hotgauge synth: %s\n", err.c_str());
                return kExitCantCreat;
            }
            const auto left = synth::frameSchedule(spec, Side::Left);
            const auto right = synth::frameSchedule(spec, Side::Right);
            const CameraModel leftCam = renderer.camera(Side::Left);
            std::vector<io::TruthRow> truth;
            size_t li = 0, ri = 0;
            // Frame by frame index, so a pair's two images are rendered together.
            for (int index = 0; index < spec.timing.frames; ++index) {
                if (li < left.size() && left[li].index == index) {
                    const synth::FrameTime& f = left[li++];
                    if (const std::string err =
                            writer.writeFrame(Side::Left, {f.index, f.monoNs}, renderer.frame(Side::Left, f));
                        !err.empty()) {
                        std::fprintf(stderr, "hotgauge synth: %s\n", err.c_str());
                        return kExitCantCreat;
                    }
                    const synth::Truth t = synth::truthAt(spec, f.exposureS, leftCam);
                    truth.push_back({f.index, f.monoNs, t.diameterMm, t.axisPointMm[0], t.axisPointMm[1],
                                     t.axisPointMm[2], t.present});
                    presentCount += t.present;
                    ++leftWritten;
                }
                if (ri < right.size() && right[ri].index == index) {
                    const synth::FrameTime& f = right[ri++];
                    if (const std::string err = writer.writeFrame(Side::Right, {f.index, f.monoNs},
                                                                  renderer.frame(Side::Right, f));
                        !err.empty()) {
                        std::fprintf(stderr, "hotgauge synth: %s\n", err.c_str());
                        return kExitCantCreat;
                    }
                    ++rightWritten;
                }
                progress.show("recording frames", index + 1, spec.timing.frames);
            }
            if (const std::string err = writer.finish(truth); !err.empty()) {
                std::fprintf(stderr, "hotgauge synth: %s\n", err.c_str());
                return kExitCantCreat;
            }
        }
    } catch (const cv::Exception& e) {
        std::fprintf(stderr, "hotgauge synth: rendering failed: %s\n", e.what());
        return kExitFailure;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "hotgauge synth: rendering failed: %s\n", e.what());
        return kExitFailure;
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("synth: %dx%d, seed %llu, %.1f s\n", spec.left.widthPx, spec.left.heightPx,
                static_cast<unsigned long long>(spec.seed), seconds);
    if (shots)
        std::printf("  shots:     %s/shots (%d intrinsic views, 4 board shots)\n", outDir.c_str(),
                    intrinsicCount);
    if (recording) {
        std::printf(
            "  recording: %s/recording (%d left, %d right of %d frames; %d dropped; bar present in %d)\n",
            outDir.c_str(), leftWritten, rightWritten, spec.timing.frames,
            2 * spec.timing.frames - leftWritten - rightWritten, presentCount);
    }
    return kExitOk;
}

}  // namespace hotgauge::tools
