// Rendered calibration shots fed to calibrateShots.
#include "core/synth/rendered_calibration.h"

#include <memory>
#include <string>
#include <vector>

namespace hotgauge::synth {

calib::ShotCalibration calibrateRenderedStation(Renderer& renderer,
                                                const std::optional<Intrinsics> given[2]) {
    const SceneSpec& spec = renderer.spec();
    calib::ShotSet shots;
    for (Side s : {Side::Left, Side::Right}) {
        const size_t k = static_cast<size_t>(sideIndex(s));
        if (given && given[k]) {
            shots.givenIntrinsics[k] = *given[k];
        } else {
            // Rendered on first use (all views of one camera at once, sharing the ray tables).
            auto views = std::make_shared<std::vector<cv::Mat>>();
            for (int i = 0; i < spec.calibration.intrinsicViews; ++i)
                shots.intrinsics[k].push_back(
                    {std::string(sideName(s)) + std::to_string(i), "", [&renderer, views, s, i](cv::Mat& m) {
                         if (views->empty()) *views = renderer.intrinsicShots(s);
                         if (i >= static_cast<int>(views->size())) return std::string("no view");
                         m = (*views)[static_cast<size_t>(i)];
                         return std::string();
                     }});
        }
        for (bool high : {false, true}) {
            calib::ShotImage shot;
            shot.name = high ? "high" : "low";
            shot.load = [&renderer, high, s](cv::Mat& m) {
                m = renderer.boardShot(high, s);
                return std::string();
            };
            (high ? shots.high[k] : shots.low[k]) = std::move(shot);
        }
    }
    calib::ShotOptions opt;
    opt.board = spec.board;
    opt.givenLowHeightMm = spec.calibration.lowBoardZMm;
    opt.givenHighHeightMm = spec.calibration.highBoardZMm;
    return calib::calibrateShots(shots, opt);
}

}  // namespace hotgauge::synth
