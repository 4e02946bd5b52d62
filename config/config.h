// The typed, validated, immutable configuration of hotgauge and the functions that load it.
#pragma once

#include <array>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/camera.h"
#include "core/measure/measure.h"
#include "core/scene_spec.h"
#include "core/side.h"
#include "io/modbus_words.h"  // io::WordOrder only (header, no link): plc.word_order_mode is one

namespace hotgauge::config {

// The only file layout this build reads; a file must say so with `version: 1`.
inline constexpr int kConfigVersion = 1;

// A choice key holds an enum once the file is read; its YAML spellings are one table per enum,
// `choiceNames(E)`, listing every value in the order the schema (and its "one of ..." error) names
// them. Keying the table by value, not by position, lets a module's enum keep its own order.
template <class E>
struct ChoiceName {
    E value;
    const char* name;
};

enum class StateDirMode { Required, Optional };
inline std::span<const ChoiceName<StateDirMode>> choiceNames(StateDirMode) {
    static constexpr ChoiceName<StateDirMode> kNames[] = {{StateDirMode::Required, "required"},
                                                          {StateDirMode::Optional, "optional"}};
    return kNames;
}

// The V4L2 fourccs a live camera may ask for.
enum class PixelFormat { Grey, Y16, Yuyv, Mjpg };
inline std::span<const ChoiceName<PixelFormat>> choiceNames(PixelFormat) {
    static constexpr ChoiceName<PixelFormat> kNames[] = {{PixelFormat::Grey, "GREY"},
                                                         {PixelFormat::Y16, "Y16"},
                                                         {PixelFormat::Yuyv, "YUYV"},
                                                         {PixelFormat::Mjpg, "MJPG"}};
    return kNames;
}

enum class CameraMode { V4l2, Replay, Synthetic };
inline std::span<const ChoiceName<CameraMode>> choiceNames(CameraMode) {
    static constexpr ChoiceName<CameraMode> kNames[] = {
        {CameraMode::V4l2, "v4l2"}, {CameraMode::Replay, "replay"}, {CameraMode::Synthetic, "synthetic"}};
    return kNames;
}

enum class ReplayLoop { Once, Loop };
inline std::span<const ChoiceName<ReplayLoop>> choiceNames(ReplayLoop) {
    static constexpr ChoiceName<ReplayLoop> kNames[] = {{ReplayLoop::Once, "once"},
                                                        {ReplayLoop::Loop, "loop"}};
    return kNames;
}

enum class ReplayPace { Recorded, Max };
inline std::span<const ChoiceName<ReplayPace>> choiceNames(ReplayPace) {
    static constexpr ChoiceName<ReplayPace> kNames[] = {{ReplayPace::Recorded, "recorded"},
                                                        {ReplayPace::Max, "max"}};
    return kNames;
}

enum class ReplayDecode { Each, Preload };
inline std::span<const ChoiceName<ReplayDecode>> choiceNames(ReplayDecode) {
    static constexpr ChoiceName<ReplayDecode> kNames[] = {{ReplayDecode::Each, "each"},
                                                          {ReplayDecode::Preload, "preload"}};
    return kNames;
}

inline std::span<const ChoiceName<io::WordOrder>> choiceNames(io::WordOrder) {
    static constexpr ChoiceName<io::WordOrder> kNames[] = {{io::WordOrder::ABCD, "ABCD"},
                                                           {io::WordOrder::CDAB, "CDAB"},
                                                           {io::WordOrder::BADC, "BADC"},
                                                           {io::WordOrder::DCBA, "DCBA"}};
    return kNames;
}

enum class AlarmLatch { Unlatched, Latched };
inline std::span<const ChoiceName<AlarmLatch>> choiceNames(AlarmLatch) {
    static constexpr ChoiceName<AlarmLatch> kNames[] = {{AlarmLatch::Unlatched, "unlatched"},
                                                        {AlarmLatch::Latched, "latched"}};
    return kNames;
}

// tolerance.sigma_rule_mode: a valid diameter less sure than a quarter of the tolerance in force
// is published not valid (pipeline::applySigmaRule).
enum class SigmaRule { Off, On };
inline std::span<const ChoiceName<SigmaRule>> choiceNames(SigmaRule) {
    static constexpr ChoiceName<SigmaRule> kNames[] = {{SigmaRule::On, "on"}, {SigmaRule::Off, "off"}};
    return kNames;
}

inline std::span<const ChoiceName<measure::BoardInterpolation>> choiceNames(measure::BoardInterpolation) {
    static constexpr ChoiceName<measure::BoardInterpolation> kNames[] = {
        {measure::BoardInterpolation::Exact, "exact"}, {measure::BoardInterpolation::Image, "image"}};
    return kNames;
}

inline std::span<const ChoiceName<measure::PlanarMode>> choiceNames(measure::PlanarMode) {
    static constexpr ChoiceName<measure::PlanarMode> kNames[] = {{measure::PlanarMode::On, "on"},
                                                                 {measure::PlanarMode::Off, "off"}};
    return kNames;
}

// spdlog's levels under the names io::setLogLevel takes.
enum class LogLevel { Trace, Debug, Info, Warn, Error, Critical, Off };
inline std::span<const ChoiceName<LogLevel>> choiceNames(LogLevel) {
    static constexpr ChoiceName<LogLevel> kNames[] = {
        {LogLevel::Trace, "trace"}, {LogLevel::Debug, "debug"}, {LogLevel::Info, "info"},
        {LogLevel::Warn, "warn"},   {LogLevel::Error, "error"}, {LogLevel::Critical, "critical"},
        {LogLevel::Off, "off"}};
    return kNames;
}

// The YAML spelling of a choice value ("?" for one missing from its table, a bug). Defined after
// every table: for io:: and measure:: enums ADL would not look in config::, plain lookup must.
template <class E>
[[nodiscard]] const char* choiceName(E value) {
    for (const ChoiceName<E>& c : choiceNames(value))
        if (c.value == value) return c.name;
    return "?";
}

// The value spelled `text`, exactly as the schema accepts it; nullopt for anything else.
template <class E>
[[nodiscard]] std::optional<E> parseChoice(std::string_view text) {
    for (const ChoiceName<E>& c : choiceNames(E{}))
        if (text == c.name) return c.value;
    return std::nullopt;
}

// The measuring station as built: the calibration board and the two heights it is laid at.
struct StationConfig {
    BoardSpec board;
    // Board surface heights in the plant's datum; the gauge maps image positions between them.
    double lowBoardHeightMm = 0.0;
    double highBoardHeightMm = 500.0;
    // Plant height of the cameras' optical centres as measured on site; 0 = not given. Calibration
    // checks the cameras it finds against it (a second check of the board's scale).
    double cameraHeightMm = 0.0;
    // The bar's direction through the station in degrees, in the calibrated world's x/y plane
    // (the low board's: 0 = its x axis, 90 = world +y, counter-clockwise seen from the cameras;
    // mod 180); -1 = not given. `hotgauge calibrate` warns when the diameter's expected sigma
    // there is above measurement.max_diameter_sigma_mm or half of it.
    double barDirectionDeg = -1.0;
    // The station's calibration (`hotgauge calibrate`); "" in synthetic mode: the daemon
    // calibrates from the rendered shots at start.
    std::string calibrationFile;
    // Where the daemon keeps what it learns (the PLC's setpoints): "" = $STATE_DIRECTORY (set by
    // systemd's StateDirectory=) or /var/lib/hotgauge.
    std::string stateDir;
    // Required: hotgauged does not start (exit 73) when the state dir cannot be written;
    // Optional: it starts, says so, and the PLC's setpoints apply without being kept.
    StateDirMode stateDirMode = StateDirMode::Required;
};

// One real camera. A zero size means "take it from the images"; intrinsics, when given, override
// the ones found by calibration (their imageSize is the width/height above, or 0 x 0).
struct CameraConfig {
    int widthPx = 0;
    int heightPx = 0;
    double responseGamma = 1.0;  // 1 = linear machine-vision camera; a consumer camera ~2.2
    std::optional<Intrinsics> intrinsics;
    // The live camera (source.camera_mode v4l2).
    std::string devicePath;                       // "/dev/video0" (left), "/dev/video1" (right) by default
    PixelFormat pixelFormat = PixelFormat::Grey;  // V4L2 fourcc
    double frameRateHz = 0.0;                     // 0 = the driver's
    double exposureUs = 0.0;                      // 0 = leave the driver's
    int gain = -1;                                // driver units; -1 = leave the driver's
    int bufferCount = 4;                          // mmap buffers queued to the driver
};

[[nodiscard]] inline CameraConfig cameraOnDevice(std::string devicePath) {
    CameraConfig c;
    c.devicePath = std::move(devicePath);
    return c;
}

// Where the daemon's frames come from.
struct SourceConfig {
    // V4l2 (cameras.*), Replay (a recording), Synthetic (rendered live)
    CameraMode mode = CameraMode::Synthetic;
    std::string replayDir;  // recording folder (docs/formats.md) for mode replay
    ReplayLoop replayLoop = ReplayLoop::Once;
    ReplayPace replayPace =
        ReplayPace::Recorded;  // Recorded (its own timestamps) or Max (as fast as measured)
    ReplayDecode replayDecode = ReplayDecode::Each;  // Each frame as it is replayed, or Preload all at start
};

// The PLC interface (docs/registers.md).
struct PlcConfig {
    std::string listenAddress = "127.0.0.1:1502";  // Modbus TCP server "ADDR:PORT"; "" = no server
    int unitId = 1;
    io::WordOrder wordOrder = io::WordOrder::ABCD;  // of every 32-bit value
    int maxClients = 16;
    double idleTimeoutS = 60.0;
    std::string pushAddress;  // "HOST:PORT" of a PLC whose holding registers get the block; "" = off
    int pushUnitId = 1;
    int pushFirstRegister = 0;  // where in the PLC the block goes
    double pushPeriodMs = 100.0;
};

// The product's tolerance (defaults until the PLC writes setpoints) and how alarms behave.
struct ToleranceConfig {
    double nominalMm = 190.0;
    double toleranceMinusMm = 1.0;
    double tolerancePlusMm = 1.0;
    double warningFraction = 0.8;
    int productId = 0;
    int debounceCount = 3;
    double hysteresisFraction = 0.1;
    AlarmLatch latch = AlarmLatch::Unlatched;  // Latched: alarms stay until acknowledged (register 109)
    SigmaRule sigmaRule =
        SigmaRule::Off;  // On: a diameter less sure than a quarter of the tolerance is not valid
};

struct BarStatisticsConfig {
    int startCount = 3;
    int endCount = 5;
    double headExclusionS = 1.0;
    double tailExclusionS = 1.0;
};

// hotgauged as a system service (docs/operations.md).
struct ServiceConfig {
    // Start-up waits this long for both cameras to deliver before it reports itself ready anyway,
    // degraded (status bit 8); 0 = ready as soon as the registers are served.
    double cameraWaitS = 20.0;
};

struct OutputConfig {
    std::string csvFile;  // every published measurement appended (docs/formats.md); "" = none
    // Past this size the CSV is renamed FILE.1 (FILE.1 to FILE.2, ...) and a new one begun; 0 =
    // never. About 200 MB a day at 30 pairs/s.
    double csvMaxMb = 100.0;
    int csvKeepCount = 10;  // rotated files kept; the oldest beyond this are removed
};

// How a frame pair is measured (core/measure). Defaults are the engine's own.
// The engine's own options (core/measure/measure.h): the schema binds its keys to their fields,
// so the defaults and the values are MeasureOptions' (one knob = its field and one schema row).
// The cameras' response gammas come from cameras.*, the edge map from srf_model_file.
struct MeasurementConfig {
    measure::MeasureOptions options;
    std::string srfModelFile;  // structured-forest model for the fused band's edges; "" = model-fitted edges
};

struct PairingConfig {
    double toleranceMs = 0.0;  // 0 = half the left camera's frame period
    double maxWaitMs = 0.0;    // 0 = four left frame periods
};

struct LoggingConfig {
    LogLevel level = LogLevel::Info;
};

struct Config {
    int version = kConfigVersion;
    StationConfig station;
    std::array<CameraConfig, 2> cameras = {cameraOnDevice("/dev/video0"),
                                           cameraOnDevice("/dev/video1")};  // by sideIndex
    // The synthetic scene. Its board and its board-shot heights are the station's (one physical
    // board), so synthetic.board and synthetic.calibration.{low,high}BoardZMm are copied from
    // `station` when the file is loaded; the scene's world frame is the plant's datum.
    SceneSpec synthetic;
    MeasurementConfig measurement;
    PairingConfig pairing;
    SourceConfig source;
    PlcConfig plc;
    ToleranceConfig tolerance;
    BarStatisticsConfig barStatistics;
    OutputConfig output;
    ServiceConfig service;
    LoggingConfig logging;

    [[nodiscard]] const CameraConfig& camera(Side side) const { return cameras[sideIndex(side)]; }
};

// Equal when every key of the schema has the same value (and the same intrinsics blocks exist).
[[nodiscard]] bool operator==(const Config& a, const Config& b);
// The dotted paths of the keys whose values differ (a reload's log says what changed).
[[nodiscard]] std::vector<std::string> changedKeys(const Config& a, const Config& b);

// Exactly one of the two is set: a config that passed every check, or a one-line error
// "FILE:LINE:COLUMN: key.path: reason" (line and column 1-based).
struct ConfigResult {
    std::shared_ptr<const Config> config;
    std::string error;

    [[nodiscard]] bool ok() const { return config != nullptr; }
};

// Reads, parses and validates a file. Never throws.
[[nodiscard]] ConfigResult loadConfigFile(const std::string& path);
// As loadConfigFile, for text already in memory; `name` stands for the file in messages.
// loadConfigFile, or the defaults when `path` is empty (a command's optional --config).
[[nodiscard]] ConfigResult loadConfigOrDefaults(const std::string& path);
[[nodiscard]] ConfigResult loadConfigString(const std::string& text, const std::string& name);

// Every key at its default (what an empty `version: 1` file gives).
[[nodiscard]] Config defaultConfig();

// The engine's options from a loaded config (its measurement section and the cameras' response).
// Not the edge-map model (measurement.srf_model_file): loading a file is io's, configureEdgeMap.
[[nodiscard]] measure::MeasureOptions measureOptions(const Config& config);

// The complete config as YAML, every key present and commented with unit, range and meaning.
// Loading the text back gives an equal config.
[[nodiscard]] std::string renderConfigYaml(const Config& config);

// The key reference of docs/configuration.md (from its marker line to the end of the file).
[[nodiscard]] std::string configReferenceMarkdown();

// The first line of configReferenceMarkdown(); everything after it in the doc is generated.
inline constexpr const char* kReferenceMarker =
    "<!-- Generated by `hotgauge print-config --reference`; do not edit below this line. -->";

}  // namespace hotgauge::config
