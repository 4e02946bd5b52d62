// The physically based renderer of the synthetic station: rays per pixel, supersampled
// silhouettes, optics blur on linear radiance, then the sensor (noise, gain, gamma, clip, bits).
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "core/camera.h"
#include "core/scene_spec.h"
#include "core/side.h"
#include "core/synth/scene.h"

namespace hotgauge::synth {

// Everything in view during one exposure.
struct Exposure {
    BarState bar;  // bar.present == false: no bar (and no glow)
    std::vector<SteamBlob> steam;
    bool hasBoard = false;
    Pose boardToWorld;
    bool ambientLit = false;  // calibration lighting (ambientRadiance) instead of the bar's glow
};

// The recording's scene at scene time timeS: the bar (barStateAt) and the steam (steamAt).
[[nodiscard]] Exposure recordingExposure(const SceneSpec& spec, double timeS);
// A calibration shot: the board at boardToWorld under ambient light, no bar.
[[nodiscard]] Exposure boardExposure(const Pose& boardToWorld);

// Radiance (linear, fraction of full scale) and surface id of one ray from `eye`. Ids: 0 none,
// 1 floor, 2 roller, 3 bar side, 4 head face, 5 tail face, 6 black square, 7 white board;
// bits 8.. one per steam blob in front; kNearLimbBit near a darkened limb.
struct RaySample {
    float radiance = 0.0f;
    std::uint32_t id = 0;
};
[[nodiscard]] RaySample traceRay(const SceneSpec& spec, const Exposure& exposure, const cv::Vec3d& eye,
                                 const cv::Vec3d& dirWorld);

// Optics: Gaussian blur of linear radiance (CV_32F in, CV_32F out); sigma <= 0 copies.
[[nodiscard]] cv::Mat applyOpticsBlur(const cv::Mat& radiance, double sigmaPx);
void applyOpticsBlur(const cv::Mat& radiance, double sigmaPx, cv::Mat& out);  // reuses out's buffer
// Sensor: gain, shot noise (fullWellElectrons), read noise, gamma, clip to full scale and
// quantise to sensor.bitDepth (CV_8U or CV_16U). Deterministic in noiseSeed (row-wise streams,
// independent of the thread count).
[[nodiscard]] cv::Mat applySensor(const cv::Mat& blurredRadiance, const SensorSpec& sensor,
                                  std::uint64_t noiseSeed);

// Renders views of one SceneSpec. Thread-bound: call it from one thread at a time; it
// parallelises inside with cv::parallel_for_. Holds per-camera ray tables (normalised image
// coordinates at every pixel corner, built on first use) and work buffers reused per image.
class Renderer {
  public:
    explicit Renderer(const SceneSpec& spec);

    [[nodiscard]] const SceneSpec& spec() const { return spec_; }
    [[nodiscard]] const CameraModel& camera(Side side) const { return cameras_[sideIndex(side)]; }

    // Pixel-integrated linear radiance (CV_32F, before optics and sensor): each pixel is the
    // mean of its four corner rays, or of supersampling^2 sub-pixel rays when a silhouette
    // crosses it (a quarter of that, at least 4, inside a darkened limb).
    [[nodiscard]] cv::Mat radiance(Side side, const Exposure& exposure);
    // radiance -> optics -> applySensor. The optics: applyOpticsBlur, redone on a half-pixel grid
    // near the pixels radiance() supersampled (the blur acts on the radiance before the pixel
    // integrates it; renderer.cpp, refineBlurNearSharpRadiance).
    [[nodiscard]] cv::Mat image(Side side, const Exposure& exposure, std::uint64_t noiseKey);
    // One recording frame at its own exposure time (noise keyed by seed, side and index).
    [[nodiscard]] cv::Mat frame(Side side, const FrameTime& when);
    [[nodiscard]] cv::Mat boardShot(bool high, Side side);
    [[nodiscard]] std::vector<cv::Mat> intrinsicShots(Side side);

    // Pixels supersampled by the last radiance() call.
    [[nodiscard]] std::int64_t supersampledPixels() const { return supersampled_; }

  private:
    const cv::Mat& rayTable(Side side);
    void radianceInto(Side side, const Exposure& exposure, cv::Mat& out);
    void indexMixedPixels(int w, int h);
    void refineBlurNearSharpRadiance(double sigmaPx, cv::Mat& blurred) const;

    // A supersampled pixel of the last radiance() call: the means of its sub-pixel samples per
    // quarter (x half + 2 y half), sorted by index = y * width + x.
    struct MixedPixel {
        int index;
        float quarter[4];
    };

    SceneSpec spec_;
    CameraModel cameras_[2];
    cv::Mat rays_[2];             // CV_32FC2, (h + 1) x (w + 1)
    cv::Mat cornerRadiance_;      // CV_32F,   (h + 1) x (w + 1)
    cv::Mat cornerId_;            // CV_32S,   (h + 1) x (w + 1)
    cv::Mat radiance_, blurred_;  // CV_32F, h x w: image()'s intermediates, reused
    std::int64_t supersampled_ = 0;
    std::vector<MixedPixel> mixed_;
    std::vector<int> mixedRowStart_;  // mixed_ of row y: [mixedRowStart_[y], mixedRowStart_[y + 1])
    int mixedWidth_ = 0;
};

}  // namespace hotgauge::synth
