// `hotgauge synth`: renders the calibration shots and a dual-camera recording with ground truth.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <opencv2/core.hpp>
#include <string>
#include <unistd.h>

#include "config/config.h"
#include "core/synth/renderer.h"
#include "core/synth/scene.h"
#include "io/recording.h"
#include "tools/commands.h"

namespace hotgauge::tools {

namespace {

void printSynthUsage(std::FILE* out) {
    std::fprintf(out,
                 "usage: hotgauge synth --out DIR [--config FILE] [--frames N] [--seed N]\n"
                 "                      [--no-shots] [--no-recording] [--size WxH]\n\n"
                 "Renders the synthetic measuring station: calibration shots and a dual-camera\n"
                 "recording with ground truth (docs/formats.md).\n\n"
                 "  --out DIR       output folder; writes DIR/shots/ (intrinsics/{left,right}/*.png,\n"
                 "                  boards/{low,high}/{left,right}.png) and DIR/recording/\n"
                 "                  ({left,right}/NNNNNN.png, {left,right}_timestamps.csv, truth.csv)\n"
                 "  --config FILE   take the scene from the file's `synthetic` section (default: the\n"
                 "                  built-in demo scene)\n"
                 "  --frames N      left frames to render (overrides timing.frames; 0 = none)\n"
                 "  --seed N        random seed (overrides seed): the same seed gives the same files\n"
                 "  --no-shots      do not render the calibration shots\n"
                 "  --no-recording  do not render the recording\n"
                 "  --size WxH      image size of both cameras; focal length and principal-point\n"
                 "                  offsets scale with the width, so the field of view stays\n"
                 "  --help          this text\n\n"
                 "exit codes: 0 ok, 1 rendering failed, 64 bad command line, 73 cannot write output,\n"
                 "            78 bad configuration\n");
}

bool parseInt(const std::string& s, long long& out) {
    if (s.empty()) return false;
    char* end = nullptr;
    out = std::strtoll(s.c_str(), &end, 10);
    return end && *end == '\0';
}

bool parseSize(const std::string& s, int& w, int& h) {
    const auto x = s.find('x');
    if (x == std::string::npos) return false;
    long long a = 0, b = 0;
    if (!parseInt(s.substr(0, x), a) || !parseInt(s.substr(x + 1), b)) return false;
    if (a < 16 || b < 16 || a > 20000 || b > 20000) return false;
    w = static_cast<int>(a);
    h = static_cast<int>(b);
    return true;
}

void resize(SynthCameraSpec& c, int w, int h) {
    const double scale = static_cast<double>(w) / c.widthPx;
    c.focalPx *= scale;
    c.principalOffsetXPx *= scale;
    c.principalOffsetYPx *= scale;
    c.widthPx = w;
    c.heightPx = h;
}

struct Progress {
    bool tty = isatty(STDERR_FILENO) != 0;
    int lastPercent = -1;
    void show(const char* what, int done, int total) {
        const int percent = total > 0 ? done * 100 / total : 100;
        if (!tty && percent / 10 == lastPercent / 10 && done != total) return;  // logs: every 10 %
        lastPercent = percent;
        std::fprintf(stderr, tty ? "\rsynth: %s %d/%d" : "synth: %s %d/%d\n", what, done, total);
        if (tty && done == total) std::fprintf(stderr, "\n");
        std::fflush(stderr);
    }
};

}  // namespace

int runSynth(const std::vector<std::string>& args) {
    std::string outDir, configPath, sizeArg;
    long long frames = -1, seed = -1;
    bool shots = true, recording = true, haveSeed = false;
    for (size_t i = 0; i < args.size(); ++i) {
        const std::string& a = args[i];
        auto value = [&](std::string& v) {
            if (i + 1 >= args.size()) return false;
            v = args[++i];
            return true;
        };
        std::string v;
        if (a == "--help" || a == "-h") {
            printSynthUsage(stdout);
            return kExitOk;
        } else if (a == "--out") {
            if (!value(outDir)) break;
        } else if (a == "--config") {
            if (!value(configPath)) break;
        } else if (a == "--frames") {
            if (!value(v) || !parseInt(v, frames) || frames < 0 || frames > 1000000) {
                std::fprintf(stderr, "hotgauge synth: --frames needs a count 0..1000000\n");
                return kExitUsage;
            }
        } else if (a == "--seed") {
            if (!value(v) || !parseInt(v, seed) || seed < 0) {
                std::fprintf(stderr, "hotgauge synth: --seed needs a non-negative integer\n");
                return kExitUsage;
            }
            haveSeed = true;
        } else if (a == "--size") {
            if (!value(sizeArg)) break;
        } else if (a == "--no-shots") {
            shots = false;
        } else if (a == "--no-recording") {
            recording = false;
        } else {
            std::fprintf(stderr, "hotgauge synth: unknown option '%s'; see 'hotgauge synth --help'\n", a.c_str());
            return kExitUsage;
        }
    }
    if (!args.empty() && (args.back() == "--out" || args.back() == "--config" || args.back() == "--size")) {
        std::fprintf(stderr, "hotgauge synth: %s needs a value\n", args.back().c_str());
        return kExitUsage;
    }
    if (outDir.empty()) {
        std::fprintf(stderr, "hotgauge synth: --out DIR is required; see 'hotgauge synth --help'\n");
        return kExitUsage;
    }

    SceneSpec spec;
    if (!configPath.empty()) {
        const config::ConfigResult loaded = config::loadConfigFile(configPath);
        if (!loaded.ok()) {
            std::fprintf(stderr, "hotgauge synth: %s\n", loaded.error.c_str());
            return kExitConfig;
        }
        spec = loaded.config->synthetic;
    }
    if (frames >= 0) spec.timing.frames = static_cast<int>(frames);
    if (haveSeed) spec.seed = static_cast<std::uint64_t>(seed);
    if (!sizeArg.empty()) {
        int w = 0, h = 0;
        if (!parseSize(sizeArg, w, h)) {
            std::fprintf(stderr, "hotgauge synth: --size needs WIDTHxHEIGHT (16..20000 each), not '%s'\n", sizeArg.c_str());
            return kExitUsage;
        }
        resize(spec.left, w, h);
        resize(spec.right, w, h);
    }

    const auto t0 = std::chrono::steady_clock::now();
    int intrinsicCount = 0, leftWritten = 0, rightWritten = 0, presentCount = 0;
    try {
        synth::Renderer renderer(spec);
        Progress progress;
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
                    if (const std::string err = io::writeImage(path, renderer.boardShot(high, side)); !err.empty()) {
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
                    if (const std::string err = writer.writeFrame(Side::Left, {f.index, f.monoNs}, renderer.frame(Side::Left, f));
                        !err.empty()) {
                        std::fprintf(stderr, "hotgauge synth: %s\n", err.c_str());
                        return kExitCantCreat;
                    }
                    const synth::Truth t = synth::truthAt(spec, f.exposureS, leftCam);
                    truth.push_back({f.index, f.monoNs, t.diameterMm, t.axisPointMm[0], t.axisPointMm[1], t.axisPointMm[2],
                                     t.present});
                    presentCount += t.present;
                    ++leftWritten;
                }
                if (ri < right.size() && right[ri].index == index) {
                    const synth::FrameTime& f = right[ri++];
                    if (const std::string err = writer.writeFrame(Side::Right, {f.index, f.monoNs}, renderer.frame(Side::Right, f));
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
    if (shots) std::printf("  shots:     %s/shots (%d intrinsic views, 4 board shots)\n", outDir.c_str(), intrinsicCount);
    if (recording) {
        std::printf("  recording: %s/recording (%d left, %d right of %d frames; %d dropped; bar present in %d)\n",
                    outDir.c_str(), leftWritten, rightWritten, spec.timing.frames,
                    2 * spec.timing.frames - leftWritten - rightWritten, presentCount);
    }
    return kExitOk;
}

}  // namespace hotgauge::tools
