// The config schema tables and cross-field rules; adding a section is one table and one line.
#include "config/schema.h"

#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>

namespace hotgauge::config {
namespace {

// Wide enough for any plant coordinate yet small enough to catch a value in the wrong unit.
constexpr double kWorldMm = 100000.0;

// A row's member reached through a function, its type erased: an enum field (a choice key) or a
// field of a struct the section holds (a module's own options). Made by choice() and inside().
template <class S>
struct BoundMember {
    ValueType type;
    std::function<ValueRef(S&)> bind;
    const std::vector<std::string>* names = nullptr;  // a choice's
};

template <class T>
ValueRef refTo(T& value) {
    if constexpr (std::is_enum_v<T>)
        return choiceRef(value);
    else
        return &value;
}

template <class T>
constexpr ValueType valueTypeOfField() {
    if constexpr (std::is_enum_v<T>)
        return ValueType::Choice;
    else if constexpr (std::is_same_v<T, double>)
        return ValueType::Real;
    else if constexpr (std::is_same_v<T, std::string>)
        return ValueType::Text;
    else
        return ValueType::Integer;
}

template <class T>
const std::vector<std::string>* namesOf() {
    if constexpr (std::is_enum_v<T>)
        return &choiceSpellings<T>();
    else
        return nullptr;
}

// `reach` (S& -> T&) finds the field.
template <class T, class S, class Reach>
BoundMember<S> boundTo(Reach reach) {
    return {valueTypeOfField<T>(), [reach](S& s) { return refTo(reach(s)); }, namesOf<T>()};
}

// A choice key's row member: `choice(&SourceConfig::mode)`.
template <class S, class E>
BoundMember<S> choice(E S::*member) {
    static_assert(std::is_enum_v<E>, "a choice key's field is an enum");
    return boundTo<E, S>([member](S& s) -> E& { return s.*member; });
}

// A row member inside a struct the section holds: `inside(&MeasurementConfig::options,
// &measure::MeasureOptions::virtualBoards)`, and one level deeper.
template <class S, class A, class T>
BoundMember<S> inside(A S::*outer, T A::*inner) {
    return boundTo<T, S>([outer, inner](S& s) -> T& { return s.*outer.*inner; });
}
template <class S, class A, class B, class T>
BoundMember<S> inside(A S::*outer, B A::*middle, T B::*inner) {
    return boundTo<T, S>([outer, middle, inner](S& s) -> T& { return s.*outer.*middle.*inner; });
}

template <class S>
using Member = std::variant<double S::*, int S::*, std::int64_t S::*, std::uint64_t S::*, std::string S::*,
                            BoundMember<S>>;

// One row of a section table.
template <class S>
struct Key {
    const char* key;
    Member<S> member;
    const char* unit;
    Range range;
    const char* description;
    bool required = false;
};

Range closed(double min, double max) { return {min, max, false, false}; }
Range aboveZero(double max) { return {0.0, max, true, false}; }
Range belowMax(double min, double max) { return {min, max, false, true}; }

template <class S>
ValueType valueTypeOf(const Member<S>& member) {
    switch (member.index()) {
        case 0:
            return ValueType::Real;
        case 4:
            return ValueType::Text;
        case 5:
            return std::get<BoundMember<S>>(member).type;
        default:
            return ValueType::Integer;
    }
}

// The fields of one table; `locate` (Config& -> S&) finds the struct the members belong to.
template <class S, class Locate>
std::vector<FieldInfo> makeFields(const std::string& sectionPath, Locate locate,
                                  const std::vector<Key<S>>& keys) {
    std::vector<FieldInfo> fields;
    for (const Key<S>& k : keys) {
        FieldInfo f;
        f.key = k.key;
        f.path = sectionPath.empty() ? f.key : sectionPath + "." + f.key;
        f.type = valueTypeOf(k.member);
        f.unit = k.unit;
        f.range = k.range;
        if (const auto* b = std::get_if<BoundMember<S>>(&k.member); b && b->names) f.choices = *b->names;
        f.required = k.required;
        f.description = k.description;
        const Member<S> member = k.member;
        f.bind = [locate, member](Config& c) -> ValueRef {
            S& s = locate(c);
            return std::visit(
                [&s](const auto& m) -> ValueRef {
                    if constexpr (std::is_same_v<std::decay_t<decltype(m)>, BoundMember<S>>) {
                        return m.bind(s);
                    } else {
                        return &(s.*m);
                    }
                },
                member);
        };
        fields.push_back(std::move(f));
    }
    return fields;
}

std::string lastComponent(const std::string& path) {
    const auto dot = path.rfind('.');
    return dot == std::string::npos ? path : path.substr(dot + 1);
}

template <class S>
SectionInfo makeSection(std::string path, std::string description, S& (*locate)(Config&),
                        const std::vector<Key<S>>& keys) {
    SectionInfo section;
    section.key = lastComponent(path);
    section.fields = makeFields<S>(path, locate, keys);
    section.path = std::move(path);
    section.description = std::move(description);
    return section;
}

// A section that exists only when the file has it; `locate` finds the optional holding it.
template <class S>
SectionInfo makeOptionalSection(std::string path, std::string description,
                                std::optional<S>& (*locate)(Config&), const std::vector<Key<S>>& keys) {
    SectionInfo section;
    section.key = lastComponent(path);
    // The fields reach through the optional, which create() fills before any field is touched.
    section.fields = makeFields<S>(
        path, [locate](Config& c) -> S& { return *locate(c); }, keys);
    section.path = std::move(path);
    section.description = std::move(description);
    section.optional = true;
    section.present = [locate](Config& c) { return locate(c).has_value(); };
    section.create = [locate](Config& c) {
        if (!locate(c)) locate(c).emplace();
    };
    return section;
}

// A section that only groups sub-sections.
SectionInfo groupSection(std::string path, std::string description) {
    SectionInfo section;
    section.key = lastComponent(path);
    section.path = std::move(path);
    section.description = std::move(description);
    return section;
}

const std::vector<Key<SynthCameraSpec>> kSynthCameraKeys = {
    {"position_x_mm", &SynthCameraSpec::positionXMm, "mm", closed(-kWorldMm, kWorldMm), "optical centre, x"},
    {"position_y_mm", &SynthCameraSpec::positionYMm, "mm", closed(-kWorldMm, kWorldMm), "optical centre, y"},
    {"position_z_mm", &SynthCameraSpec::positionZMm, "mm", closed(-kWorldMm, kWorldMm),
     "optical centre, z (height); must be above the bar and the high board"},
    {"look_at_x_mm", &SynthCameraSpec::lookAtXMm, "mm", closed(-kWorldMm, kWorldMm),
     "a point on the optical axis, x"},
    {"look_at_y_mm", &SynthCameraSpec::lookAtYMm, "mm", closed(-kWorldMm, kWorldMm),
     "a point on the optical axis, y"},
    {"look_at_z_mm", &SynthCameraSpec::lookAtZMm, "mm", closed(-kWorldMm, kWorldMm),
     "a point on the optical axis, z"},
    {"roll_deg", &SynthCameraSpec::rollDeg, "deg", closed(-180, 180), "rotation about the optical axis"},
    {"width_px", &SynthCameraSpec::widthPx, "px", closed(16, 16384), "image width"},
    {"height_px", &SynthCameraSpec::heightPx, "px", closed(16, 16384), "image height"},
    {"focal_px", &SynthCameraSpec::focalPx, "px", closed(10, 100000), "focal length (square pixels)"},
    {"principal_offset_x_px", &SynthCameraSpec::principalOffsetXPx, "px", closed(-8192, 8192),
     "principal point right of the image centre; must stay inside the image"},
    {"principal_offset_y_px", &SynthCameraSpec::principalOffsetYPx, "px", closed(-8192, 8192),
     "principal point below the image centre; must stay inside the image"},
    {"k1", &SynthCameraSpec::k1, "", closed(-2, 2), "radial distortion coefficient (OpenCV)"},
    {"k2", &SynthCameraSpec::k2, "", closed(-2, 2), "radial distortion coefficient (OpenCV)"},
    {"p1", &SynthCameraSpec::p1, "", closed(-0.1, 0.1), "tangential distortion coefficient (OpenCV)"},
    {"p2", &SynthCameraSpec::p2, "", closed(-0.1, 0.1), "tangential distortion coefficient (OpenCV)"},
    {"k3", &SynthCameraSpec::k3, "", closed(-2, 2), "radial distortion coefficient (OpenCV)"},
};

const std::vector<Key<CameraConfig>> kCameraKeys = {
    {"width_px", &CameraConfig::widthPx, "px", closed(0, 65535), "image width; 0 = take it from the images"},
    {"height_px", &CameraConfig::heightPx, "px", closed(0, 65535),
     "image height; 0 = take it from the images"},
    {"response_gamma_exponent", &CameraConfig::responseGamma, "", closed(1, 3),
     "the camera's response curve, undone before any edge model: 1 = linear, ~2.2 = consumer camera"},
    {"device_path", &CameraConfig::devicePath, "", {}, "V4L2 device node (source.camera_mode v4l2)"},
    {"pixel_format_mode",
     choice(&CameraConfig::pixelFormat),
     "",
     {},
     "V4L2 pixel format asked for; a driver granting another is refused"},
    {"frame_rate_hz", &CameraConfig::frameRateHz, "Hz", closed(0, 1000),
     "frame rate asked for; 0 = the driver's"},
    {"exposure_us", &CameraConfig::exposureUs, "us", closed(0, 1.0e7),
     "exposure time (V4L2 absolute exposure, 100 us steps); 0 = leave the driver's"},
    {"gain_count", &CameraConfig::gain, "", closed(-1, 1000000),
     "analogue gain in the driver's units; -1 = leave it"},
    {"buffer_count", &CameraConfig::bufferCount, "", closed(2, 32), "mmap buffers queued to the driver"},
};

const std::vector<Key<Intrinsics>> kIntrinsicsKeys = {
    {"fx_px", &Intrinsics::fxPx, "px", aboveZero(100000), "focal length along x", true},
    {"fy_px", &Intrinsics::fyPx, "px", aboveZero(100000), "focal length along y", true},
    {"cx_px", &Intrinsics::cxPx, "px", closed(0, 65535),
     "principal point, x; inside the image when width_px is given", true},
    {"cy_px", &Intrinsics::cyPx, "px", closed(0, 65535),
     "principal point, y; inside the image when height_px is given", true},
    {"k1", &Intrinsics::k1, "", closed(-2, 2), "radial distortion coefficient (OpenCV)"},
    {"k2", &Intrinsics::k2, "", closed(-2, 2), "radial distortion coefficient (OpenCV)"},
    {"p1", &Intrinsics::p1, "", closed(-0.1, 0.1), "tangential distortion coefficient (OpenCV)"},
    {"p2", &Intrinsics::p2, "", closed(-0.1, 0.1), "tangential distortion coefficient (OpenCV)"},
    {"k3", &Intrinsics::k3, "", closed(-2, 2), "radial distortion coefficient (OpenCV)"},
};

std::vector<SectionInfo> buildSections() {
    std::vector<SectionInfo> s;
    // The top level holds `version` and the sections.
    {
        SectionInfo top = groupSection("", "The top level of the file.");
        FieldInfo f;
        f.key = f.path = "version";
        f.type = ValueType::Integer;
        f.range = closed(kConfigVersion, kConfigVersion);
        f.required = true;
        f.description = "layout version of the file; this build reads 1";
        f.bind = [](Config& c) -> ValueRef { return &c.version; };
        top.fields.push_back(std::move(f));
        s.push_back(std::move(top));
    }
    s.push_back(makeSection<StationConfig>(
        "station", "The measuring station as built: the calibration board and the two heights it is laid at.",
        [](Config& c) -> StationConfig& { return c.station; },
        {
            {"low_board_height_mm", &StationConfig::lowBoardHeightMm, "mm", closed(-kWorldMm, kWorldMm),
             "board surface height in the low position, in the plant's datum"},
            {"high_board_height_mm", &StationConfig::highBoardHeightMm, "mm", closed(-kWorldMm, kWorldMm),
             "board surface height in the high position; must exceed the low one"},
            {"camera_height_mm", &StationConfig::cameraHeightMm, "mm", closed(-kWorldMm, kWorldMm),
             "plant height of the cameras' optical centres, checked by hotgauge calibrate; 0 = not checked"},
            {"bar_direction_deg", &StationConfig::barDirectionDeg, "deg", closed(-1, 180),
             "the bar's direction, from the low board's x axis counter-clockwise as the cameras see it "
             "(the calibrated world's x/y plane), mod 180; hotgauge calibrate warns when the station "
             "measures the diameter poorly there; -1 = not given"},
            {"calibration_file",
             &StationConfig::calibrationFile,
             "",
             {},
             "the station's calibration (hotgauge calibrate); empty in synthetic mode: calibrated from the "
             "rendered shots"},
            {"state_dir",
             &StationConfig::stateDir,
             "",
             {},
             "where the PLC's setpoints are kept over restarts; empty = $STATE_DIRECTORY or "
             "/var/lib/hotgauge"},
            {"state_dir_mode",
             choice(&StationConfig::stateDirMode),
             "",
             {},
             "required = hotgauged exits 73 at start when the state dir cannot be written; optional = it "
             "starts with "
             "status bit 10 set and the PLC's setpoints apply without being kept over a restart"},
        }));
    s.push_back(makeSection<BoardSpec>(
        "station.board",
        "The calibration checkerboard, counted in inner corners as OpenCV's pattern size is "
        "(10 x 7 squares have 9 x 6 inner corners). The synthetic scene uses the same board.",
        [](Config& c) -> BoardSpec& { return c.station.board; },
        {
            {"inner_corners_x_count", &BoardSpec::innerCornersX, "", closed(2, 100),
             "inner corners along the board's x side"},
            {"inner_corners_y_count", &BoardSpec::innerCornersY, "", closed(2, 100),
             "inner corners along the board's y side"},
            {"square_mm", &BoardSpec::squareMm, "mm", closed(1, 1000), "side of one square"},
            {"margin_mm", &BoardSpec::marginMm, "mm", closed(0, 1000),
             "white border around the squares (the corner detector needs it)"},
        }));
    s.push_back(groupSection("cameras", "The two real cameras."));
    const char* const sides[] = {"left", "right"};
    for (int side = 0; side < 2; ++side) {
        const std::string path = std::string("cameras.") + sides[side];
        auto locate = side == 0 ? +[](Config& c) -> CameraConfig& { return c.cameras[0]; }
                                : +[](Config& c) -> CameraConfig& { return c.cameras[1]; };
        s.push_back(makeSection<CameraConfig>(
            path,
            side == 0 ? "The left camera, the reference the right one is registered onto."
                      : "The right camera.",
            locate, kCameraKeys));
        auto locateIntrinsics =
            side == 0 ? +[](Config& c) -> std::optional<Intrinsics>& { return c.cameras[0].intrinsics; }
                      : +[](Config& c) -> std::optional<Intrinsics>& { return c.cameras[1].intrinsics; };
        s.push_back(makeOptionalSection<Intrinsics>(
            path + ".intrinsics",
            "Optional fixed intrinsics (OpenCV's pinhole and distortion model) instead of calibrated "
            "ones. When the block is present fx_px, fy_px, cx_px and cy_px are required.",
            locateIntrinsics, kIntrinsicsKeys));
    }
    s.push_back(makeSection<SceneSpec>(
        "synthetic",
        "The synthetic scene that `hotgauge synth` renders. World frame: millimetres, z up, the "
        "plant's datum; its board and board heights are the station's.",
        [](Config& c) -> SceneSpec& { return c.synthetic; },
        {
            {"seed", &SceneSpec::seed, "", closed(0, 4294967295.0),
             "seed of every random draw (noise, jitter, steam, drops): same seed, same recording"},
        }));
    s.push_back(makeSection<SynthCameraSpec>(
        "synthetic.left_camera", "The synthetic left camera: pose and optics.",
        [](Config& c) -> SynthCameraSpec& { return c.synthetic.left; }, kSynthCameraKeys));
    s.push_back(makeSection<SynthCameraSpec>(
        "synthetic.right_camera", "The synthetic right camera: pose and optics.",
        [](Config& c) -> SynthCameraSpec& { return c.synthetic.right; }, kSynthCameraKeys));
    s.push_back(makeSection<BarSpec>(
        "synthetic.bar",
        "The glowing round bar. It lies horizontally; its axis passes through (axis_x_mm, axis_y_mm, "
        "height_mm) with direction (sin yaw, cos yaw, 0).",
        [](Config& c) -> BarSpec& { return c.synthetic.bar; },
        {
            {"diameter_mm", &BarSpec::diameterMm, "mm", closed(1, 2000), "bar diameter"},
            {"taper_mm_per_m", &BarSpec::taperMmPerM, "mm/m", closed(-100, 100),
             "diameter change per metre along the axis, towards the head"},
            {"axis_x_mm", &BarSpec::axisXMm, "mm", closed(-kWorldMm, kWorldMm), "a point of the axis, x"},
            {"axis_y_mm", &BarSpec::axisYMm, "mm", closed(-kWorldMm, kWorldMm), "a point of the axis, y"},
            {"height_mm", &BarSpec::heightMm, "mm", closed(-kWorldMm, kWorldMm),
             "axis height; the bar's underside must be above the floor"},
            {"yaw_deg", &BarSpec::yawDeg, "deg", closed(-180, 180), "axis direction; 0 is along world +y"},
            {"length_mm", &BarSpec::lengthMm, "mm", aboveZero(1.0e6), "bar length"},
            {"head_start_mm", &BarSpec::headStartMm, "mm", closed(-1.0e12, 1.0e12),
             "axial position of the head at t = 0 (huge: the head never shows)"},
            {"speed_mm_per_s", &BarSpec::speedMmPerS, "mm/s", closed(-kWorldMm, kWorldMm),
             "axial speed; moves the head and the surface texture"},
            {"lateral_jitter_mm", &BarSpec::lateralJitterMm, "mm", closed(0, 1000),
             "amplitude of smooth random motion across the axis"},
            {"height_jitter_mm", &BarSpec::heightJitterMm, "mm", closed(0, 1000),
             "amplitude of smooth random motion up and down"},
            {"jitter_period_s", &BarSpec::jitterPeriodS, "s", aboveZero(1000),
             "correlation time of the jitter"},
            {"radiance_fraction", &BarSpec::radiance, "", closed(0, 4),
             "linear radiance of the bar as a fraction of sensor full scale"},
            {"limb_darkening_coefficient", &BarSpec::limbDarkening, "", closed(0, 1),
             "u in L = L0 (1 - u (1 - cos(emission angle)))"},
            {"scale_contrast_fraction", &BarSpec::scaleContrast, "", closed(0, 1),
             "relative amplitude of the surface scale texture"},
            {"scale_size_mm", &BarSpec::scaleSizeMm, "mm", aboveZero(10000),
             "characteristic size of scale patches"},
            {"absent_fraction", &BarSpec::absentFraction, "", closed(0, 1),
             "fraction of frames with no bar in view (gaps between bars)"},
        }));
    s.push_back(makeSection<FloorSpec>(
        "synthetic.floor", "The roller table under the bar, lit by the bar's glow.",
        [](Config& c) -> FloorSpec& { return c.synthetic.floor; },
        {
            {"z_mm", &FloorSpec::zMm, "mm", closed(-kWorldMm, kWorldMm), "height of the floor plane"},
            {"radiance_fraction", &FloorSpec::radiance, "", closed(0, 4),
             "ambient radiance as a fraction of full scale"},
            {"glow_fraction", &FloorSpec::glow, "", closed(0, 4),
             "extra radiance next to the bar, as a fraction of full scale"},
            {"glow_falloff_mm", &FloorSpec::glowFalloffMm, "mm", aboveZero(kWorldMm),
             "distance from the bar over which the glow halves"},
            {"roller_pitch_mm", &FloorSpec::rollerPitchMm, "mm", aboveZero(kWorldMm),
             "distance between rollers along the table"},
            {"roller_width_mm", &FloorSpec::rollerWidthMm, "mm", closed(0, kWorldMm),
             "width of one roller; at most the pitch"},
            {"roller_radiance_fraction", &FloorSpec::rollerRadiance, "", closed(0, 4),
             "radiance of the rollers as a fraction of full scale"},
        }));
    s.push_back(makeSection<SteamSpec>(
        "synthetic.steam", "Steam or scale clouds between the cameras and the bar.",
        [](Config& c) -> SteamSpec& { return c.synthetic.steam; },
        {
            {"blob_count", &SteamSpec::blobsPerFrame, "", closed(0, 1000),
             "clouds drawn in each frame; 0 = none"},
            {"radius_mm", &SteamSpec::radiusMm, "mm", aboveZero(kWorldMm), "radius of one cloud"},
            {"opacity_fraction", &SteamSpec::opacity, "", closed(0, 1), "opacity at a cloud's centre"},
            {"radiance_fraction", &SteamSpec::radiance, "", closed(0, 4),
             "radiance of a cloud as a fraction of full scale"},
        }));
    s.push_back(makeSection<SensorSpec>(
        "synthetic.sensor", "The image sensor and optics shared by both synthetic cameras.",
        [](Config& c) -> SensorSpec& { return c.synthetic.sensor; },
        {
            {"bit_depth_bits", &SensorSpec::bitDepth, "bits", closed(8, 16), "pixel depth: 8 or 16"},
            {"blur_sigma_px", &SensorSpec::blurSigmaPx, "px", closed(0, 50),
             "Gaussian optics blur, applied to linear radiance"},
            {"exposure_gain_coefficient", &SensorSpec::exposureGain, "", aboveZero(1000),
             "multiplies radiance; above 1 / bar radiance the bar saturates"},
            {"full_well_electrons", &SensorSpec::fullWellElectrons, "electrons", closed(0, 1.0e7),
             "full-well capacity, which sets the shot noise; 0 disables it"},
            {"read_noise_fraction", &SensorSpec::readNoiseFraction, "", closed(0, 1),
             "read noise as a fraction of full scale; 0 disables it"},
            {"gamma_exponent", &SensorSpec::gamma, "", closed(1, 3),
             "response exponent: 1 = linear machine-vision camera, 2.2 = consumer camera"},
            {"supersampling_count", &SensorSpec::supersampling, "", closed(1, 32),
             "samples per pixel side on silhouette and board edges"},
        }));
    s.push_back(makeSection<TimingSpec>(
        "synthetic.timing", "Frame timing of the two synthetic cameras; the left one is the reference.",
        [](Config& c) -> TimingSpec& { return c.synthetic.timing; },
        {
            {"fps_hz", &TimingSpec::fps, "Hz", aboveZero(1000), "frame rate of the left camera"},
            {"frame_count", &TimingSpec::frames, "", closed(1, 1000000), "left frames to render"},
            {"right_offset_ms", &TimingSpec::rightOffsetMs, "ms", closed(-1000, 1000),
             "right exposure relative to the left one; less than one frame period"},
            {"right_drift_ppm", &TimingSpec::rightDriftPpm, "ppm", closed(-10000, 10000),
             "relative error of the right camera's frame period"},
            {"drop_fraction", &TimingSpec::dropProbability, "", belowMax(0, 0.5),
             "probability that a camera drops a frame"},
            {"timestamp_jitter_us", &TimingSpec::timestampJitterUs, "us", closed(0, 100000),
             "noise of the kernel timestamps"},
            {"start_ns", &TimingSpec::startNs, "ns", closed(0, 1.0e18),
             "monotonic-clock timestamp of the first left frame"},
        }));
    s.push_back(makeSection<CalibrationShotSpec>(
        "synthetic.calibration_shots",
        "The calibration shots: hand-held board views for the intrinsics, and the board laid at the "
        "station's low and high heights.",
        [](Config& c) -> CalibrationShotSpec& { return c.synthetic.calibration; },
        {
            {"intrinsic_view_count", &CalibrationShotSpec::intrinsicViews, "", closed(3, 200),
             "board poses per camera for the intrinsics"},
            {"intrinsic_distance_mm", &CalibrationShotSpec::intrinsicDistanceMm, "mm", aboveZero(kWorldMm),
             "typical distance of the hand-held board from the camera"},
            {"board_centre_x_mm", &CalibrationShotSpec::boardCentreXMm, "mm", closed(-kWorldMm, kWorldMm),
             "where the laid board's centre is, x (the bar's place)"},
            {"board_centre_y_mm", &CalibrationShotSpec::boardCentreYMm, "mm", closed(-kWorldMm, kWorldMm),
             "where the laid board's centre is, y"},
            {"board_yaw_deg", &CalibrationShotSpec::boardYawDeg, "deg", closed(-180, 180),
             "rotation of the laid board about z"},
            {"ambient_radiance_fraction", &CalibrationShotSpec::ambientRadiance, "", closed(0, 4),
             "illumination of the board shots as a fraction of full scale"},
        }));
    s.push_back(makeSection<MeasurementConfig>(
        "measurement", "How each frame pair is measured (docs/accuracy.md).",
        [](Config& c) -> MeasurementConfig& { return c.measurement; },
        {
            {"board_interpolation_mode",
             inside(&MeasurementConfig::options, &measure::MeasureOptions::boardInterpolation),
             "",
             {},
             "virtual boards: exact = the board's 3-D pose interpolated; image = the paper's corner "
             "interpolation"},
            {"virtual_board_count",
             inside(&MeasurementConfig::options, &measure::MeasureOptions::virtualBoards), "",
             closed(3, 1001),
             "virtual boards cached at start, from a little below the low board to a little above the high "
             "one"},
            {"test_band_half_px",
             inside(&MeasurementConfig::options, &measure::MeasureOptions::testBandHalfPx), "px",
             closed(4, 2000), "half length along the bar of the registration test band (the paper's P_re)"},
            {"measure_half_length_mm",
             inside(&MeasurementConfig::options, &measure::MeasureOptions::measureHalfLengthMm), "mm",
             closed(20, kWorldMm), "profiles within this distance of the measuring section are used"},
            {"profile_spacing_px",
             inside(&MeasurementConfig::options, &measure::MeasureOptions::profiles,
                    &measure::ProfileOptions::spacingPx),
             "px", closed(1, 1000), "distance between profiles across the bar"},
            {"max_profile_count",
             inside(&MeasurementConfig::options, &measure::MeasureOptions::profiles,
                    &measure::ProfileOptions::maxProfiles),
             "", closed(4, 10000), "profiles per camera and frame at most"},
            {"min_profile_count",
             inside(&MeasurementConfig::options, &measure::MeasureOptions::minProfilesPerCamera), "",
             closed(3, 10000),
             "clean profiles a camera must give at the measuring section for a valid diameter"},
            {"edge_sigma_guess_px",
             inside(&MeasurementConfig::options, &measure::MeasureOptions::profiles,
                    &measure::ProfileOptions::sigmaGuessPx),
             "px", closed(0.3, 4), "expected optics blur; used as is where saturation hides it"},
            {"clip_level_fraction",
             inside(&MeasurementConfig::options, &measure::MeasureOptions::profiles,
                    &measure::ProfileOptions::clipLevel),
             "", closed(0.5, 1), "samples at or above this fraction of full scale are treated as saturated"},
            {"min_contrast_fraction",
             inside(&MeasurementConfig::options, &measure::MeasureOptions::profiles,
                    &measure::ProfileOptions::minContrast),
             "", closed(0.001, 1),
             "bar minus background, as a fraction of full scale, below which there is no bar"},
            {"max_residual_mm", inside(&MeasurementConfig::options, &measure::MeasureOptions::maxResidualMm),
             "mm", aboveZero(1000),
             "the two cameras' silhouettes may disagree this much before a pair is not valid"},
            {"max_diameter_sigma_mm",
             inside(&MeasurementConfig::options, &measure::MeasureOptions::maxDiameterSigmaMm), "mm",
             aboveZero(1000),
             "a pair whose diameter uncertainty (1 sigma) is larger is not valid: the cameras' geometry "
             "(a baseline near the bar's direction) or its profiles cannot fix the diameter"},
            {"min_abs_qr_percent", inside(&MeasurementConfig::options, &measure::MeasureOptions::minAbsQr),
             "%", closed(0, 100),
             "registration quality |Q_R| below which the planar branch gives no planar diameter (NaN); "
             "validity does not use it"},
            {"srf_model_file",
             &MeasurementConfig::srfModelFile,
             "",
             {},
             "structured random forest model (OpenCV ximgproc, .yml.gz) whose edge map locates the edges in "
             "the fused "
             "band (the paper's edge step, planar diameter); empty = the model-fitted edge locator; a "
             "missing or bad "
             "file stops start-up"},
            {"planar_mode",
             inside(&MeasurementConfig::options, &measure::MeasureOptions::planar),
             "",
             {},
             "the paper's planar branch (registration, fusion, planar diameter and Q_R in the CSV), run "
             "behind the registers on its own threads; off = the true diameter alone"},
        }));
    s.push_back(makeSection<PairingConfig>(
        "pairing", "Pairing the two cameras' frames by timestamp.",
        [](Config& c) -> PairingConfig& { return c.pairing; },
        {
            {"tolerance_ms", &PairingConfig::toleranceMs, "ms", closed(0, 10000),
             "largest timestamp difference of a pair; 0 = half the left camera's frame period"},
            {"max_wait_ms", &PairingConfig::maxWaitMs, "ms", closed(0, 10000),
             "a frame waits at most this long for its partner; 0 = four left frame periods"},
        }));
    s.push_back(makeSection<SourceConfig>(
        "source", "Where the daemon's frames come from (hotgauged; the offline tool reads recordings).",
        [](Config& c) -> SourceConfig& { return c.source; },
        {
            {"camera_mode",
             choice(&SourceConfig::mode),
             "",
             {},
             "v4l2 = the live cameras of cameras.*; replay = a recording; synthetic = the scene of "
             "synthetic.* rendered live"},
            {"replay_dir",
             &SourceConfig::replayDir,
             "",
             {},
             "recording folder replayed in replay mode (docs/formats.md)"},
            {"replay_loop_mode",
             choice(&SourceConfig::replayLoop),
             "",
             {},
             "once = stop at its end; loop = start again"},
            {"replay_pace_mode",
             choice(&SourceConfig::replayPace),
             "",
             {},
             "recorded = at its timestamps, dropping what cannot be measured; max = every pair, as fast as "
             "measured"},
            {"replay_decode_mode",
             choice(&SourceConfig::replayDecode),
             "",
             {},
             "each = decode every frame as it is replayed; preload = decode them all into memory at start (a "
             "2.7K "
             "PNG takes longer to decode than a frame period)"},
        }));
    s.push_back(makeSection<PlcConfig>(
        "plc", "The PLC interface: Modbus TCP server and client push (docs/registers.md).",
        [](Config& c) -> PlcConfig& { return c.plc; },
        {
            {"listen_address",
             &PlcConfig::listenAddress,
             "",
             {},
             "ADDR:PORT the Modbus TCP server listens on (a plant: its own interface, port 502); empty = no "
             "server"},
            {"unit_id", &PlcConfig::unitId, "", closed(0, 255),
             "Modbus unit id answered (and 0xFF, the TCP guide's non-significant value); requests for others "
             "are ignored"},
            {"word_order_mode",
             choice(&PlcConfig::wordOrder),
             "",
             {},
             "order of the two registers and their bytes in every 32-bit value; ABCD = high word first"},
            {"max_client_count", &PlcConfig::maxClients, "", closed(1, 256),
             "concurrent Modbus connections; at the cap the one idle longest gives way"},
            {"idle_timeout_s", &PlcConfig::idleTimeoutS, "s", closed(1, 86400),
             "a silent connection is closed after this"},
            {"push_address",
             &PlcConfig::pushAddress,
             "",
             {},
             "HOST:PORT of a PLC whose holding registers get registers 0-19 of the measurement block (FC 16; "
             "the map version 3 block: 20-23 are not pushed); empty = off"},
            {"push_unit_id", &PlcConfig::pushUnitId, "", closed(0, 255), "unit id of the PLC written to"},
            {"push_first_register", &PlcConfig::pushFirstRegister, "", closed(0, 65515),
             "first holding register in the PLC that gets register 0 of the block"},
            {"push_period_ms", &PlcConfig::pushPeriodMs, "ms", closed(10, 60000),
             "how often the block is written"},
        }));
    s.push_back(makeSection<ToleranceConfig>(
        "tolerance",
        "The product's tolerance until the PLC writes its setpoints (registers 100-108), and the alarms.",
        [](Config& c) -> ToleranceConfig& { return c.tolerance; },
        {
            {"nominal_mm", &ToleranceConfig::nominalMm, "mm", aboveZero(5000), "nominal diameter"},
            {"tolerance_minus_mm", &ToleranceConfig::toleranceMinusMm, "mm", closed(0, 1000),
             "allowed below nominal"},
            {"tolerance_plus_mm", &ToleranceConfig::tolerancePlusMm, "mm", closed(0, 1000),
             "allowed above nominal"},
            {"warning_fraction", &ToleranceConfig::warningFraction, "", closed(0, 1),
             "the warning band starts at this fraction of the tolerance"},
            {"product_id", &ToleranceConfig::productId, "", closed(0, 65535),
             "product number shown until the PLC sets one"},
            {"debounce_count", &ToleranceConfig::debounceCount, "", closed(1, 1000),
             "consecutive valid measurements beyond a limit to raise an alarm (and inside it to clear one)"},
            {"hysteresis_fraction", &ToleranceConfig::hysteresisFraction, "", closed(0, 1),
             "of the tolerance: how far inside its limit a measurement must be to clear an alarm"},
            {"latch_mode",
             choice(&ToleranceConfig::latch),
             "",
             {},
             "latched = alarms stay until acknowledged (register 109); unlatched = they clear by themselves"},
            {"sigma_rule_mode",
             choice(&ToleranceConfig::sigmaRule),
             "",
             {},
             "on = a valid diameter whose uncertainty (registers 20-21) exceeds a quarter of the smaller "
             "tolerance in force (the PLC's setpoints, else these) is published not valid; off = only "
             "measurement.max_diameter_sigma_mm limits it"},
        }));
    s.push_back(makeSection<BarStatisticsConfig>(
        "bar_statistics", "Statistics of each bar going through (registers 12-18).",
        [](Config& c) -> BarStatisticsConfig& { return c.barStatistics; },
        {
            {"start_count", &BarStatisticsConfig::startCount, "", closed(1, 1000),
             "consecutive pairs with a bar in view that start a bar"},
            {"end_count", &BarStatisticsConfig::endCount, "", closed(1, 1000),
             "consecutive pairs without one that end it"},
            {"head_exclusion_s", &BarStatisticsConfig::headExclusionS, "s", closed(0, 3600),
             "diameters this long after the bar appears are not counted (a head length at the line speed)"},
            {"tail_exclusion_s", &BarStatisticsConfig::tailExclusionS, "s", closed(0, 3600),
             "nor this long before it leaves"},
        }));
    s.push_back(makeSection<OutputConfig>(
        "output", "What the daemon writes besides its registers.",
        [](Config& c) -> OutputConfig& { return c.output; },
        {
            {"csv_file",
             &OutputConfig::csvFile,
             "",
             {},
             "every published measurement appended as a CSV row (docs/formats.md); empty = none"},
            {"csv_max_mb", &OutputConfig::csvMaxMb, "MB", closed(0, 1e6),
             "past this size the CSV is renamed FILE.1 (FILE.1 to FILE.2, ...) and a new one begun with "
             "the header; 0 = never (about 200 MB a day at 30 pairs/s)"},
            {"csv_keep_count", &OutputConfig::csvKeepCount, "", closed(1, 1000),
             "rotated CSV files kept (FILE.1 newest); older ones are removed"},
        }));
    s.push_back(makeSection<ServiceConfig>(
        "service", "hotgauged as a system service (docs/operations.md).",
        [](Config& c) -> ServiceConfig& { return c.service; },
        {
            {"camera_wait_s", &ServiceConfig::cameraWaitS, "s", closed(0, 3600),
             "start-up waits this long for both cameras before reporting ready, degraded; 0 = do not wait"},
        }));
    s.push_back(makeSection<LoggingConfig>(
        "logging", "Log output.", [](Config& c) -> LoggingConfig& { return c.logging; },
        {
            {"level", choice(&LoggingConfig::level), "", {}, "least severe message written"},
        }));

    // Children follow from the paths, so a new section cannot be forgotten by its parent.
    for (SectionInfo& child : s) {
        if (child.path.empty()) continue;
        const auto dot = child.path.rfind('.');
        const std::string parent = dot == std::string::npos ? "" : child.path.substr(0, dot);
        for (SectionInfo& p : s) {
            if (p.path == parent) p.children.push_back(child.key);
        }
    }
    return s;
}

std::optional<Violation> fail(std::vector<std::string> paths, std::string reason) {
    return Violation{std::move(paths), std::move(reason)};
}

std::vector<RuleInfo> buildRules() {
    std::vector<RuleInfo> r;
    r.push_back({"station.high_board_height_mm must exceed station.low_board_height_mm.",
                 [](const Config& c) -> std::optional<Violation> {
                     if (c.station.highBoardHeightMm > c.station.lowBoardHeightMm) return {};
                     return fail({"station.high_board_height_mm", "station.low_board_height_mm"},
                                 "the high board (" + formatReal(c.station.highBoardHeightMm) +
                                     " mm) must be above the low board (station.low_board_height_mm " +
                                     formatReal(c.station.lowBoardHeightMm) + " mm)");
                 }});
    r.push_back({"station.bar_direction_deg is -1 (not given) or a direction from 0 to 180.",
                 [](const Config& c) -> std::optional<Violation> {
                     const double d = c.station.barDirectionDeg;
                     if (d == -1.0 || d >= 0.0) return {};
                     return fail({"station.bar_direction_deg"}, "a direction is from 0 to 180 degrees (" +
                                                                    formatReal(d) +
                                                                    " given; -1 = not given)");
                 }});
    const char* const sides[] = {"left", "right"};
    for (int side = 0; side < 2; ++side) {
        const std::string cam = std::string("cameras.") + sides[side];
        r.push_back({cam + ".width_px and height_px are both 0 (from the images) or both given.",
                     [side, cam](const Config& c) -> std::optional<Violation> {
                         const CameraConfig& k = c.cameras[side];
                         if ((k.widthPx == 0) == (k.heightPx == 0)) return {};
                         return fail(
                             {k.widthPx == 0 ? cam + ".width_px" : cam + ".height_px",
                              k.widthPx == 0 ? cam + ".height_px" : cam + ".width_px"},
                             "width_px and height_px must both be 0 (take from the images) or both set");
                     }});
        r.push_back({cam + ".intrinsics: the principal point lies inside the image when its size is given.",
                     [side, cam](const Config& c) -> std::optional<Violation> {
                         const CameraConfig& k = c.cameras[side];
                         if (!k.intrinsics || k.widthPx == 0) return {};
                         if (k.intrinsics->cxPx >= k.widthPx)
                             return fail({cam + ".intrinsics.cx_px", cam + ".width_px"},
                                         "principal point outside the image (width_px " +
                                             std::to_string(k.widthPx) + ")");
                         if (k.intrinsics->cyPx >= k.heightPx)
                             return fail({cam + ".intrinsics.cy_px", cam + ".height_px"},
                                         "principal point outside the image (height_px " +
                                             std::to_string(k.heightPx) + ")");
                         return {};
                     }});
    }
    r.push_back(
        {"The bar's underside (synthetic.bar.height_mm - diameter_mm / 2) is above synthetic.floor.z_mm.",
         [](const Config& c) -> std::optional<Violation> {
             const BarSpec& b = c.synthetic.bar;
             if (b.heightMm - b.diameterMm / 2 > c.synthetic.floor.zMm) return {};
             return fail({"synthetic.bar.height_mm", "synthetic.bar.diameter_mm", "synthetic.floor.z_mm"},
                         "the bar's underside (height_mm - diameter_mm / 2 = " +
                             formatReal(b.heightMm - b.diameterMm / 2) +
                             " mm) must be above the floor (synthetic.floor.z_mm " +
                             formatReal(c.synthetic.floor.zMm) + " mm)");
         }});
    for (int side = 0; side < 2; ++side) {
        const std::string cam = std::string("synthetic.") + sides[side] + "_camera";
        auto spec = [side](const Config& c) -> const SynthCameraSpec& {
            return side == 0 ? c.synthetic.left : c.synthetic.right;
        };
        r.push_back(
            {cam + ".position_z_mm is above the bar's top and above station.high_board_height_mm.",
             [spec, cam](const Config& c) -> std::optional<Violation> {
                 const double z = spec(c).positionZMm;
                 const BarSpec& b = c.synthetic.bar;
                 if (z <= b.heightMm + b.diameterMm / 2)
                     return fail(
                         {cam + ".position_z_mm", "synthetic.bar.height_mm", "synthetic.bar.diameter_mm"},
                         "the camera (" + formatReal(z) + " mm) must be above the bar's top (" +
                             formatReal(b.heightMm + b.diameterMm / 2) + " mm)");
                 if (z <= c.station.highBoardHeightMm)
                     return fail({cam + ".position_z_mm", "station.high_board_height_mm"},
                                 "the camera (" + formatReal(z) +
                                     " mm) must be above the high board (station.high_board_height_mm " +
                                     formatReal(c.station.highBoardHeightMm) + " mm)");
                 return {};
             }});
        r.push_back({cam + ": the look-at point differs from the position.",
                     [spec, cam](const Config& c) -> std::optional<Violation> {
                         const SynthCameraSpec& k = spec(c);
                         if (k.lookAtXMm != k.positionXMm || k.lookAtYMm != k.positionYMm ||
                             k.lookAtZMm != k.positionZMm)
                             return {};
                         return fail(
                             {cam + ".look_at_x_mm", cam + ".look_at_y_mm", cam + ".look_at_z_mm",
                              cam + ".position_x_mm", cam + ".position_y_mm", cam + ".position_z_mm"},
                             "the look-at point equals the position, which leaves no viewing direction");
                     }});
        r.push_back({cam + ": the principal point (image centre plus offset) lies inside the image.",
                     [spec, cam](const Config& c) -> std::optional<Violation> {
                         const SynthCameraSpec& k = spec(c);
                         if (std::abs(k.principalOffsetXPx) >= k.widthPx / 2.0)
                             return fail({cam + ".principal_offset_x_px", cam + ".width_px"},
                                         "principal point outside the image (offset beyond width_px / 2 = " +
                                             formatReal(k.widthPx / 2.0) + ")");
                         if (std::abs(k.principalOffsetYPx) >= k.heightPx / 2.0)
                             return fail({cam + ".principal_offset_y_px", cam + ".height_px"},
                                         "principal point outside the image (offset beyond height_px / 2 = " +
                                             formatReal(k.heightPx / 2.0) + ")");
                         return {};
                     }});
    }
    r.push_back({"synthetic.floor.roller_width_mm is at most roller_pitch_mm.",
                 [](const Config& c) -> std::optional<Violation> {
                     if (c.synthetic.floor.rollerWidthMm <= c.synthetic.floor.rollerPitchMm) return {};
                     return fail({"synthetic.floor.roller_width_mm", "synthetic.floor.roller_pitch_mm"},
                                 "rollers wider than their pitch (roller_pitch_mm " +
                                     formatReal(c.synthetic.floor.rollerPitchMm) + ") would overlap");
                 }});
    r.push_back(
        {"synthetic.sensor.bit_depth_bits is 8 or 16.", [](const Config& c) -> std::optional<Violation> {
             const int b = c.synthetic.sensor.bitDepth;
             if (b == 8 || b == 16) return {};
             return fail({"synthetic.sensor.bit_depth_bits"}, "must be 8 or 16, not " + std::to_string(b));
         }});
    r.push_back(
        {"synthetic.timing.right_offset_ms is less than one frame period (1000 / fps_hz) in magnitude.",
         [](const Config& c) -> std::optional<Violation> {
             const double periodMs = 1000.0 / c.synthetic.timing.fps;
             if (std::abs(c.synthetic.timing.rightOffsetMs) < periodMs) return {};
             // Beyond a period the pairing would match the right frame to the wrong left one.
             return fail({"synthetic.timing.right_offset_ms", "synthetic.timing.fps_hz"},
                         "|right_offset_ms| must be less than one frame period (1000 / fps_hz = " +
                             formatReal(periodMs) + " ms)");
         }});
    r.push_back({"source.camera_mode v4l2 needs both cameras' width_px, height_px and distinct device_path.",
                 [](const Config& c) -> std::optional<Violation> {
                     if (c.source.mode != CameraMode::V4l2) return {};
                     for (int k = 0; k < 2; ++k) {
                         const std::string cam = std::string("cameras.") + (k == 0 ? "left" : "right");
                         if (c.cameras[k].widthPx == 0 || c.cameras[k].heightPx == 0)
                             return fail({cam + ".width_px", cam + ".height_px", "source.camera_mode"},
                                         "a live camera needs its image size (width_px and height_px): the "
                                         "driver's granted size is checked against it");
                         if (c.cameras[k].devicePath.empty())
                             return fail({cam + ".device_path", "source.camera_mode"},
                                         "a live camera needs its device");
                     }
                     if (c.cameras[0].devicePath == c.cameras[1].devicePath)
                         return fail(
                             {"cameras.right.device_path", "cameras.left.device_path"},
                             "both cameras are " + c.cameras[0].devicePath + "; each needs its own device");
                     return {};
                 }});
    r.push_back({"tolerance.tolerance_minus_mm is below tolerance.nominal_mm.",
                 [](const Config& c) -> std::optional<Violation> {
                     if (c.tolerance.toleranceMinusMm < c.tolerance.nominalMm) return {};
                     return fail({"tolerance.tolerance_minus_mm", "tolerance.nominal_mm"},
                                 "the minus tolerance must be below the nominal diameter");
                 }});
    r.push_back({"plc.listen_address and plc.push_address are HOST:PORT (or empty).",
                 [](const Config& c) -> std::optional<Violation> {
                     for (const auto& [path, v] : {std::pair<const char*, const std::string*>{
                                                       "plc.listen_address", &c.plc.listenAddress},
                                                   {"plc.push_address", &c.plc.pushAddress}}) {
                         if (v->empty()) continue;
                         const auto colon = v->rfind(':');
                         const std::string port = colon == std::string::npos ? "" : v->substr(colon + 1);
                         const bool digits = !port.empty() && port.size() <= 5 &&
                                             port.find_first_not_of("0123456789") == std::string::npos;
                         if (colon == 0 || !digits || std::stoi(port) < 1 || std::stoi(port) > 65535)
                             return fail({path}, "'" + *v + "' is not HOST:PORT with a port from 1 to 65535");
                     }
                     return {};
                 }});
    r.push_back({"source.camera_mode replay needs source.replay_dir.",
                 [](const Config& c) -> std::optional<Violation> {
                     if (c.source.mode != CameraMode::Replay || !c.source.replayDir.empty()) return {};
                     return fail({"source.replay_dir", "source.camera_mode"},
                                 "replay mode needs the recording folder");
                 }});
    return r;
}

}  // namespace

const std::vector<SectionInfo>& configSections() {
    static const std::vector<SectionInfo> sections = buildSections();
    return sections;
}

const SectionInfo* findSection(const std::string& path) {
    for (const SectionInfo& s : configSections()) {
        if (s.path == path) return &s;
    }
    return nullptr;
}

const std::vector<RuleInfo>& configRules() {
    static const std::vector<RuleInfo> rules = buildRules();
    return rules;
}

void deriveFields(Config& config) {
    config.synthetic.board = config.station.board;
    config.synthetic.calibration.lowBoardZMm = config.station.lowBoardHeightMm;
    config.synthetic.calibration.highBoardZMm = config.station.highBoardHeightMm;
    for (CameraConfig& cam : config.cameras) {
        if (cam.intrinsics) cam.intrinsics->imageSize = {cam.widthPx, cam.heightPx};
    }
}

std::string formatReal(double value) {
    // Shortest text that reads back to the same double; fixed notation unless that gets long,
    // because people read "0.0004" faster than "4e-04".
    char buf[400];
    auto res = std::to_chars(buf, buf + sizeof buf, value, std::chars_format::fixed);
    if (res.ec == std::errc() && res.ptr - buf <= 20) return std::string(buf, res.ptr);
    res = std::to_chars(buf, buf + sizeof buf, value);
    return std::string(buf, res.ptr);
}

std::string formatValue(const ValueRef& ref) {
    return std::visit(
        [](const auto& p) -> std::string {
            using T = std::remove_pointer_t<std::decay_t<decltype(p)>>;
            if constexpr (std::is_same_v<T, ChoiceRef>) {
                // The names are plain YAML scalars, as the tables spell them.
                const int i = p.get();
                return i < 0 ? "?" : (*p.names)[static_cast<size_t>(i)];
            } else if constexpr (std::is_same_v<T, double>) {
                return formatReal(*p);
            } else if constexpr (std::is_same_v<T, std::string>) {
                // Names and paths read back as plain YAML scalars; anything else is quoted.
                const std::string& v = *p;
                bool plain = !v.empty() &&
                             (std::isalnum(static_cast<unsigned char>(v[0])) || v[0] == '/' || v[0] == '.');
                for (char ch : v)
                    plain = plain && (std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' ||
                                      ch == '.' || ch == '/' || ch == '-');
                if (plain) return v;
                std::string q = "\"";
                for (char ch : v) {
                    if (ch == '"' || ch == '\\') q += '\\';
                    q += ch;
                }
                return q + "\"";
            } else {
                return std::to_string(*p);
            }
        },
        ref);
}

std::string formatRange(const FieldInfo& field) {
    if (field.type == ValueType::Text) return "text";
    if (field.type == ValueType::Choice) {
        std::string out = "one of ";
        for (size_t i = 0; i < field.choices.size(); ++i) out += (i ? ", " : "") + field.choices[i];
        return out;
    }
    auto bound = [&field](double v) {
        return field.type == ValueType::Integer ? std::to_string(static_cast<long long>(v)) : formatReal(v);
    };
    return std::string(field.range.minOpen ? "(" : "[") + bound(field.range.min) + ", " +
           bound(field.range.max) + (field.range.maxOpen ? ")" : "]");
}

const char* typeName(ValueType type) {
    switch (type) {
        case ValueType::Real:
            return "real";
        case ValueType::Integer:
            return "integer";
        case ValueType::Choice:
            return "choice";
        case ValueType::Text:
            return "text";
    }
    return "?";
}

bool inRange(const FieldInfo& field, double value) {
    const Range& r = field.range;
    const bool lowOk = r.minOpen ? value > r.min : value >= r.min;
    const bool highOk = r.maxOpen ? value < r.max : value <= r.max;
    return lowOk && highOk;
}

}  // namespace hotgauge::config
