// Benchmark of board detection on a shot whose board is not of the given size (10x7 given for a
// 9 x 6 board): milliseconds per shot against the 3000 ms target, and the ratio to the classic
// detector at full resolution (the step the detection no longer takes, baseline, same run).
#include <chrono>
#include <cstdio>
#include <opencv2/calib3d.hpp>

#include "core/calibration.h"
#include "core/synth/renderer.h"
#include "core/synth/scene.h"

namespace {

using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

}  // namespace

int main() {
    hotgauge::SceneSpec spec;  // the demo station; at 1352 x 760 as the test station renders it
    hotgauge::synth::resizeCameras(spec, 1352, 760);
    hotgauge::synth::Renderer r(spec);
    const cv::Mat shot = r.boardShot(false, hotgauge::Side::Left);
    hotgauge::BoardSpec wrong = spec.board;
    wrong.innerCornersX += 1;  // the squares counted
    wrong.innerCornersY += 1;

    auto t0 = Clock::now();
    const hotgauge::calib::BoardDetection right = hotgauge::calib::detectBoard(shot, spec.board);
    const double foundMs = msSince(t0);
    t0 = Clock::now();
    const hotgauge::calib::BoardDetection none = hotgauge::calib::detectBoard(shot, wrong);
    const double wrongMs = msSince(t0);
    t0 = Clock::now();
    const std::optional<hotgauge::BoardSpec> meant = hotgauge::calib::suggestBoardSize(shot, wrong);
    const double suggestMs = msSince(t0);
    t0 = Clock::now();
    std::vector<cv::Point2f> corners;
    const int flags = cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_FAST_CHECK;
    const bool baseFound =
        cv::findChessboardCorners(shot, cv::Size(wrong.innerCornersX, wrong.innerCornersY), corners, flags);
    const double baseMs = msSince(t0);

    std::printf("detect: 9x6 board given 9x6: %s in %.0f ms\n", right.found ? "found" : "NOT FOUND", foundMs);
    std::printf("detect: 9x6 board given 10x7: %s in %.0f ms per shot (target 3000 ms: %s)\n",
                none.found ? "FOUND" : "given up", wrongMs, wrongMs <= 3000.0 ? "met" : "MISSED");
    std::printf("detect: the 9x6 suggestion %s in %.0f ms\n", meant ? "found" : "NOT FOUND", suggestMs);
    std::printf(
        "detect: baseline classic detector at full resolution %s in %.0f ms; ratio baseline/detect %.1f\n",
        baseFound ? "FOUND" : "gave up", baseMs, baseMs / wrongMs);
    return 0;
}
