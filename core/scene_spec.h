// Parameters of a synthetic measuring station: cameras, bar, floor, sensor, timing, boards.
// Plain values with the defaults of the embedded demo; config/ fills them from YAML.
#pragma once

#include <cstdint>
#include <string>

namespace hotgauge {

// The calibration checkerboard. Counted in inner corners (OpenCV's patternSize):
// 10 x 7 squares of 80 mm have 9 x 6 inner corners.
struct BoardSpec {
    int innerCornersX = 9;
    int innerCornersY = 6;
    double squareMm = 80.0;
    double marginMm = 60.0;  // white border around the squares (the detector needs it)
};

// One synthetic camera. World frame: millimetres, z up, the low board's surface at z = 0.
struct SynthCameraSpec {
    double positionXMm = 0.0, positionYMm = 0.0, positionZMm = 5000.0;  // optical centre
    double lookAtXMm = 0.0, lookAtYMm = 0.0, lookAtZMm = 0.0;
    double rollDeg = 0.0;
    int widthPx = 2704;
    int heightPx = 1520;
    double focalPx = 2000.0;
    double principalOffsetXPx = 0.0;  // principal point relative to the image centre
    double principalOffsetYPx = 0.0;
    double k1 = -0.05, k2 = 0.01, p1 = 0.0004, p2 = -0.0003, k3 = 0.0;
};

// A glowing round bar lying horizontally. Its axis passes through (axisXMm, axisYMm, heightMm)
// with direction (sin yaw, cos yaw, 0): yaw 0 is along world +y.
struct BarSpec {
    double diameterMm = 190.0;
    double taperMmPerM = 0.0;  // diameter change per metre along the axis (towards the head)
    double axisXMm = 0.0;
    double axisYMm = 0.0;
    double heightMm = 250.0;  // axis height above z = 0
    double yawDeg = 0.0;
    double lengthMm = 20000.0;
    double headStartMm = 1.0e9;    // axial position of the head at t = 0 (huge = always present)
    double speedMmPerS = 0.0;      // axial speed; moves the head and the surface texture
    double lateralJitterMm = 0.0;  // smooth random motion across the axis (amplitude)
    double heightJitterMm = 0.0;
    double jitterPeriodS = 0.5;   // correlation time of the jitter
    double radiance = 0.8;        // linear radiance of the bar, as a fraction of sensor full scale
    double limbDarkening = 0.3;   // u in L = L0 (1 - u (1 - cos(emission angle)))
    double scaleContrast = 0.08;  // relative amplitude of the surface scale texture
    double scaleSizeMm = 25.0;    // characteristic size of scale patches
    double absentFraction = 0.0;  // fraction of frames with no bar in view (bar gaps)
};

// Roller table under the bar, lit by the bar's glow.
struct FloorSpec {
    double zMm = -200.0;            // floor plane height
    double radiance = 0.04;         // ambient radiance (fraction of full scale)
    double glow = 0.12;             // extra radiance next to the bar
    double glowFalloffMm = 400.0;   // distance over which the glow halves
    double rollerPitchMm = 1000.0;  // rollers across the table
    double rollerWidthMm = 250.0;
    double rollerRadiance = 0.07;
};

// Steam or scale clouds between the cameras and the bar.
struct SteamSpec {
    int blobsPerFrame = 0;
    double radiusMm = 60.0;
    double opacity = 0.7;
    double radiance = 0.3;
};

struct SensorSpec {
    int bitDepth = 8;                  // 8 or 16
    double blurSigmaPx = 1.0;          // optics blur, applied to linear radiance
    double exposureGain = 1.0;         // > 1 / radiance saturates the bar
    double fullWellElectrons = 10000;  // shot noise; 0 disables
    double readNoiseFraction = 0.002;  // read noise as a fraction of full scale; 0 disables
    double gamma = 1.0;                // 1 = linear machine-vision camera; 2.2 = consumer response
    int supersampling = 8;             // samples per pixel side on silhouette and board edges
};

struct TimingSpec {
    double fps = 30.0;
    int frames = 60;                   // left frames to render
    double rightOffsetMs = 4.0;        // right exposure relative to left
    double rightDriftPpm = 50.0;       // right frame period relative error
    double dropProbability = 0.0;      // per camera per frame
    double timestampJitterUs = 100.0;  // kernel timestamp noise
    std::int64_t startNs = 1'000'000'000;
};

struct CalibrationShotSpec {
    int intrinsicViews = 14;              // board poses per camera for the intrinsics
    double intrinsicDistanceMm = 2200.0;  // typical distance of a hand-held board from the camera
    double lowBoardZMm = 0.0;             // board surface heights for the two board shots
    double highBoardZMm = 500.0;
    double boardCentreXMm = 0.0;  // where the board lies (the bar's place)
    double boardCentreYMm = 0.0;
    double boardYawDeg = 0.0;
    double ambientRadiance = 0.5;  // illumination of the board shots
};

struct SceneSpec {
    SynthCameraSpec left{-1250.0, 0.0, 5000.0, 0.0, 0.0, 250.0};
    SynthCameraSpec right{1250.0, 0.0, 5000.0, 0.0, 0.0, 250.0};
    BarSpec bar;
    FloorSpec floor;
    SteamSpec steam;
    SensorSpec sensor;
    TimingSpec timing;
    BoardSpec board;
    CalibrationShotSpec calibration;
    std::uint64_t seed = 1;
};

}  // namespace hotgauge
