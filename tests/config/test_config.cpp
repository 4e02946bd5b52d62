// Config loading: the bad-file corpus (one test per file), good files, defaults, round trips, docs.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "config/config.h"
#include "config/schema.h"
#include "tests/support/tool_run.h"

namespace hotgauge::config {
namespace {

namespace fs = std::filesystem;

using testsupport::kSourceDir;
using testsupport::readText;

// ---- the bad-file corpus -------------------------------------------------------------------

std::vector<std::string> badFiles() {
    std::vector<std::string> files;
    for (const auto& entry : fs::directory_iterator(kSourceDir + "/tests/config/bad")) {
        if (entry.path().extension() == ".yaml") files.push_back(entry.path().string());
    }
    std::sort(files.begin(), files.end());
    return files;
}

// Every bad file opens with "# expect: LINE:COLUMN: key.path: reason" (everything after the file
// name in the one-line error), so the expectation sits next to the input that causes it.
std::string expectedError(const std::string& path) {
    const std::string text = readText(path);
    const std::string prefix = "# expect: ";
    if (text.rfind(prefix, 0) != 0) return "";
    return text.substr(prefix.size(), text.find('\n') - prefix.size());
}

class BadFile : public ::testing::TestWithParam<std::string> {};

TEST_P(BadFile, IsRefusedWithItsExpectedOneLineError) {
    const std::string path = GetParam();
    const std::string expect = expectedError(path);
    ASSERT_FALSE(expect.empty()) << path << " must start with '# expect: <error after the file name>'";
    const ConfigResult r = loadConfigFile(path);
    EXPECT_EQ(r.config, nullptr);
    EXPECT_FALSE(r.ok());
    EXPECT_EQ(r.error, path + ":" + expect);
    EXPECT_EQ(r.error.find('\n'), std::string::npos) << "the error must be one line";
}

TEST_P(BadFile, GivesTheSameErrorFromMemory) {
    const std::string path = GetParam();
    const ConfigResult r = loadConfigString(readText(path), "mem.yaml");
    EXPECT_FALSE(r.ok());
    EXPECT_EQ(r.error, "mem.yaml:" + expectedError(path));
}

INSTANTIATE_TEST_SUITE_P(Corpus, BadFile, ::testing::ValuesIn(badFiles()),
                         [](const ::testing::TestParamInfo<std::string>& param) {
                             return fs::path(param.param).stem().string();
                         });

TEST(BadCorpus, HasAtLeastThirtyFiles) { EXPECT_GE(badFiles().size(), 30u); }

// ---- files that cannot be read ---------------------------------------------------------------

TEST(ConfigFile, MissingFileNamesThePathAndTheCause) {
    const std::string path = kSourceDir + "/tests/config/no_such_file.yaml";
    const ConfigResult r = loadConfigFile(path);
    EXPECT_FALSE(r.ok());
    EXPECT_EQ(r.error, path + ": cannot read: No such file or directory");
}

TEST(ConfigFile, DirectoryIsRefused) {
    const std::string path = kSourceDir + "/tests/config/bad";
    const ConfigResult r = loadConfigFile(path);
    EXPECT_FALSE(r.ok());
    EXPECT_EQ(r.error, path + ": cannot read: is a directory");
}

// ---- good files -----------------------------------------------------------------------------

TEST(GoodConfig, VersionAloneGivesTheDefaults) {
    const ConfigResult r = loadConfigString("version: 1\n", "min.yaml");
    ASSERT_TRUE(r.ok()) << r.error;
    EXPECT_TRUE(r.error.empty());
    EXPECT_TRUE(*r.config == defaultConfig());
}

TEST(GoodConfig, DefaultsAreTheSceneSpecDefaults) {
    const Config c = defaultConfig();
    const SceneSpec scene;
    EXPECT_EQ(c.version, 1);
    EXPECT_EQ(c.station.board.innerCornersX, 9);
    EXPECT_EQ(c.station.board.innerCornersY, 6);
    EXPECT_EQ(c.station.board.squareMm, 80.0);
    EXPECT_EQ(c.station.lowBoardHeightMm, 0.0);
    EXPECT_EQ(c.station.highBoardHeightMm, 500.0);
    EXPECT_EQ(c.synthetic.bar.diameterMm, scene.bar.diameterMm);
    EXPECT_EQ(c.synthetic.left.positionXMm, scene.left.positionXMm);
    EXPECT_EQ(c.synthetic.right.positionXMm, scene.right.positionXMm);
    EXPECT_EQ(c.synthetic.sensor.bitDepth, scene.sensor.bitDepth);
    EXPECT_EQ(c.synthetic.timing.startNs, scene.timing.startNs);
    EXPECT_EQ(c.synthetic.seed, scene.seed);
    EXPECT_EQ(c.synthetic.calibration.lowBoardZMm, scene.calibration.lowBoardZMm);
    EXPECT_EQ(c.synthetic.calibration.highBoardZMm, scene.calibration.highBoardZMm);
    EXPECT_EQ(c.logging.level, LogLevel::Info);
    for (const CameraConfig& cam : c.cameras) {
        EXPECT_EQ(cam.widthPx, 0);
        EXPECT_FALSE(cam.intrinsics.has_value());
    }
}

TEST(GoodConfig, ExampleFileLoads) {
    const ConfigResult r = loadConfigFile(kSourceDir + "/config/hotgauge.yaml");
    ASSERT_TRUE(r.ok()) << r.error;
}

TEST(GoodConfig, ExampleFileIsThePrintedDefaults) {
    // Keeps the example complete: a new key fails this until the example is regenerated.
    EXPECT_EQ(readText(kSourceDir + "/config/hotgauge.yaml"), renderConfigYaml(defaultConfig()))
        << "regenerate with: build/tools/hotgauge print-config > config/hotgauge.yaml";
}

TEST(GoodConfig, ExampleFileMentionsEveryKey) {
    const std::string text = readText(kSourceDir + "/config/hotgauge.yaml");
    for (const SectionInfo& s : configSections()) {
        for (const FieldInfo& f : s.fields) EXPECT_NE(text.find(f.key + ":"), std::string::npos) << f.path;
    }
}

TEST(GoodConfig, SettingsReachTheirFields) {
    const ConfigResult r = loadConfigString(
        "version: 1\n"
        "station:\n"
        "  low_board_height_mm: 812.5\n"
        "  high_board_height_mm: 1312.5\n"
        "  bar_direction_deg: 37.5\n"
        "  board: {inner_corners_x_count: 7, inner_corners_y_count: 5, square_mm: 60, margin_mm: 40}\n"
        "cameras:\n"
        "  right:\n"
        "    width_px: 1920\n"
        "    height_px: 1080\n"
        "    intrinsics: {fx_px: 1800.5, fy_px: 1801, cx_px: 960, cy_px: 540.25, k1: -0.1, p2: 0.001}\n"
        "synthetic:\n"
        "  seed: 42\n"
        "  left_camera: {position_z_mm: 6000, width_px: 1920, height_px: 1080}\n"
        "  bar: {diameter_mm: 55.5, speed_mm_per_s: +3000}\n"
        "  sensor: {bit_depth_bits: 16, gamma_exponent: 2.2}\n"
        "  timing: {fps_hz: 60, frame_count: 10, drop_fraction: 0.25, start_ns: 123456789012345}\n"
        "logging: {level: \"debug\"}\n",
        "site.yaml");
    ASSERT_TRUE(r.ok()) << r.error;
    const Config& c = *r.config;
    EXPECT_EQ(c.station.lowBoardHeightMm, 812.5);
    EXPECT_EQ(c.station.barDirectionDeg, 37.5);
    EXPECT_EQ(c.station.board.innerCornersX, 7);
    EXPECT_EQ(c.station.board.squareMm, 60.0);
    // One physical board and one pair of heights: the synthetic scene takes the station's.
    EXPECT_EQ(c.synthetic.board.innerCornersX, 7);
    EXPECT_EQ(c.synthetic.board.marginMm, 40.0);
    EXPECT_EQ(c.synthetic.calibration.lowBoardZMm, 812.5);
    EXPECT_EQ(c.synthetic.calibration.highBoardZMm, 1312.5);
    EXPECT_FALSE(c.camera(Side::Left).intrinsics.has_value());
    ASSERT_TRUE(c.camera(Side::Right).intrinsics.has_value());
    const Intrinsics& in = *c.camera(Side::Right).intrinsics;
    EXPECT_EQ(in.fxPx, 1800.5);
    EXPECT_EQ(in.cyPx, 540.25);
    EXPECT_EQ(in.k1, -0.1);
    EXPECT_EQ(in.k2, 0.0);  // unset coefficients are 0, not Intrinsics' defaults
    EXPECT_EQ(in.p2, 0.001);
    EXPECT_EQ(in.imageSize, cv::Size(1920, 1080));
    EXPECT_EQ(c.synthetic.seed, 42u);
    EXPECT_EQ(c.synthetic.left.positionZMm, 6000.0);
    EXPECT_EQ(c.synthetic.left.widthPx, 1920);
    EXPECT_EQ(c.synthetic.right.widthPx, 2704);
    EXPECT_EQ(c.synthetic.bar.diameterMm, 55.5);
    EXPECT_EQ(c.synthetic.bar.speedMmPerS, 3000.0);
    EXPECT_EQ(c.synthetic.sensor.bitDepth, 16);
    EXPECT_EQ(c.synthetic.sensor.gamma, 2.2);
    EXPECT_EQ(c.synthetic.timing.fps, 60.0);
    EXPECT_EQ(c.synthetic.timing.frames, 10);
    EXPECT_EQ(c.synthetic.timing.dropProbability, 0.25);
    EXPECT_EQ(c.synthetic.timing.startNs, 123456789012345);
    EXPECT_EQ(c.logging.level, LogLevel::Debug);
}

TEST(GoodConfig, ChoicesReadIntoTheirEnums) {
    const ConfigResult r = loadConfigString(
        "version: 1\n"
        "station: {state_dir_mode: optional}\n"
        "cameras: {left: {pixel_format_mode: MJPG}}\n"
        "measurement: {board_interpolation_mode: image, planar_mode: off}\n"
        "source: {camera_mode: replay, replay_dir: rec, replay_loop_mode: loop, replay_pace_mode: max,\n"
        "         replay_decode_mode: preload}\n"
        "plc: {word_order_mode: BADC}\n"
        "tolerance: {latch_mode: latched, sigma_rule_mode: on}\n"
        "logging: {level: off}\n",
        "site.yaml");
    ASSERT_TRUE(r.ok()) << r.error;
    const Config& c = *r.config;
    EXPECT_EQ(c.station.stateDirMode, StateDirMode::Optional);
    EXPECT_EQ(c.cameras[0].pixelFormat, PixelFormat::Mjpg);
    EXPECT_EQ(c.cameras[1].pixelFormat, PixelFormat::Grey);
    // The engine's enum lists Image first, the schema "exact" first: the table maps by value.
    EXPECT_EQ(c.measurement.options.boardInterpolation, measure::BoardInterpolation::Image);
    EXPECT_EQ(measureOptions(c).boardInterpolation, measure::BoardInterpolation::Image);
    EXPECT_EQ(c.measurement.options.planar, measure::PlanarMode::Off);
    EXPECT_EQ(measureOptions(c).planar, measure::PlanarMode::Off);
    EXPECT_EQ(c.source.mode, CameraMode::Replay);
    EXPECT_EQ(c.source.replayLoop, ReplayLoop::Loop);
    EXPECT_EQ(c.source.replayPace, ReplayPace::Max);
    EXPECT_EQ(c.source.replayDecode, ReplayDecode::Preload);
    EXPECT_EQ(c.plc.wordOrder, io::WordOrder::BADC);
    EXPECT_EQ(c.tolerance.latch, AlarmLatch::Latched);
    EXPECT_EQ(c.tolerance.sigmaRule, SigmaRule::On);
    EXPECT_EQ(defaultConfig().tolerance.sigmaRule, SigmaRule::Off);
    EXPECT_EQ(c.logging.level, LogLevel::Off);
    EXPECT_EQ(measureOptions(defaultConfig()).boardInterpolation, measure::BoardInterpolation::Exact);
}

// Every name of every choice key reads back as itself and as the value its table gives it.
TEST(GoodConfig, EveryChoiceNameRoundTrips) {
    for (const SectionInfo& s : configSections()) {
        for (const FieldInfo& f : s.fields) {
            if (f.type != ValueType::Choice) continue;
            ASSERT_FALSE(f.choices.empty()) << f.path;
            for (size_t i = 0; i < f.choices.size(); ++i) {
                Config c = defaultConfig();
                if (s.optional) s.create(c);
                const ChoiceRef ref = std::get<ChoiceRef>(f.bind(c));
                ref.set(static_cast<int>(i));
                EXPECT_EQ(ref.get(), static_cast<int>(i)) << f.path << " " << f.choices[i];
                EXPECT_EQ(formatValue(ref), f.choices[i]) << f.path;
                const ConfigResult r = loadConfigString(renderConfigYaml(c), "printed.yaml");
                // camera_mode v4l2 needs sizes the defaults lack, replay a folder: a rule, not the name.
                if (!r.ok()) {
                    EXPECT_EQ(f.path, "source.camera_mode") << r.error;
                    continue;
                }
                EXPECT_TRUE(*r.config == c) << f.path << " " << f.choices[i];
            }
        }
    }
    EXPECT_EQ(parseChoice<ReplayPace>("max"), ReplayPace::Max);
    EXPECT_FALSE(parseChoice<ReplayPace>("Max").has_value());
    EXPECT_FALSE(parseChoice<LogLevel>("warning").has_value());
    EXPECT_STREQ(choiceName(io::WordOrder::DCBA), "DCBA");
    EXPECT_STREQ(choiceName(measure::BoardInterpolation::Image), "image");
}

TEST(GoodConfig, EmptySectionMeansDefaults) {
    const ConfigResult r =
        loadConfigString("version: 1\nsynthetic:\n  steam:\n  # blob_count: 3\n", "x.yaml");
    ASSERT_TRUE(r.ok()) << r.error;
    EXPECT_TRUE(*r.config == defaultConfig());
}

TEST(GoodConfig, AnchorsAndAliasesWork) {
    const ConfigResult r = loadConfigString(
        "version: 1\n"
        "synthetic:\n"
        "  left_camera: &cam {position_z_mm: 4000, focal_px: 2100}\n"
        "  right_camera: *cam\n",
        "x.yaml");
    ASSERT_TRUE(r.ok()) << r.error;
    EXPECT_EQ(r.config->synthetic.right.focalPx, 2100.0);
    EXPECT_EQ(r.config->synthetic.right.positionXMm, 1250.0);  // the alias sets only what it names
}

TEST(GoodConfig, BoundsOfClosedRangesAreAccepted) {
    const ConfigResult r = loadConfigString(
        "version: 1\nsynthetic:\n  sensor: {supersampling_count: 32, gamma_exponent: 3}\n"
        "  timing: {drop_fraction: 0.4999}\n",
        "x.yaml");
    ASSERT_TRUE(r.ok()) << r.error;
}

TEST(GoodConfig, ResultIsImmutable) {
    static_assert(std::is_same_v<decltype(ConfigResult::config), std::shared_ptr<const Config>>);
    const ConfigResult r = loadConfigString("version: 1\n", "x.yaml");
    ASSERT_TRUE(r.ok());
    const ConfigResult again = loadConfigString("version: 1\n", "x.yaml");
    EXPECT_NE(r.config.get(), again.config.get());  // each load owns its config
}

// ---- round trips ------------------------------------------------------------------------------

TEST(RoundTrip, PrintedDefaultsLoadBackEqual) {
    const std::string text = renderConfigYaml(defaultConfig());
    const ConfigResult r = loadConfigString(text, "printed.yaml");
    ASSERT_TRUE(r.ok()) << r.error;
    EXPECT_TRUE(*r.config == defaultConfig());
}

TEST(RoundTrip, PrintedConfigWithIntrinsicsAndAwkwardNumbersLoadsBackEqual) {
    Config c = defaultConfig();
    c.station.lowBoardHeightMm = 0.1 + 0.2;  // 0.30000000000000004: needs all 17 digits
    c.station.highBoardHeightMm = 1234.5678901234567;
    c.cameras[1].widthPx = 2704;
    c.cameras[1].heightPx = 1520;
    c.cameras[1].intrinsics =
        Intrinsics{2001.25, 1999.75, 1351.5, 759.5, -0.0512, 1e-7, 3.3e-5, -2e-4, 0.0, {}};
    c.synthetic.seed = 4294967295u;
    c.synthetic.bar.diameterMm = 100.0 / 3.0;
    c.synthetic.bar.heightMm = 1000;
    c.synthetic.bar.headStartMm = -9.87654321e11;
    c.synthetic.timing.startNs = 999999999999999999;
    c.synthetic.timing.dropProbability = 0.49999999999999994;
    c.logging.level = LogLevel::Critical;
    const ConfigResult r = loadConfigString(renderConfigYaml(c), "printed.yaml");
    ASSERT_TRUE(r.ok()) << r.error;
    EXPECT_TRUE(*r.config == c);
    EXPECT_EQ(r.config->station.lowBoardHeightMm, 0.1 + 0.2);
    EXPECT_EQ(r.config->synthetic.bar.diameterMm, 100.0 / 3.0);
    ASSERT_TRUE(r.config->cameras[1].intrinsics.has_value());
    EXPECT_EQ(r.config->cameras[1].intrinsics->k2, 1e-7);
    EXPECT_FALSE(r.config->cameras[0].intrinsics.has_value());
}

TEST(RoundTrip, EqualityNoticesEveryKey) {
    // Changing any one key must make the configs differ, or the round-trip tests prove nothing.
    for (const SectionInfo& s : configSections()) {
        for (const FieldInfo& f : s.fields) {
            Config a = defaultConfig();
            if (s.optional) s.create(a);
            Config b = a;
            std::visit(
                [](const auto& p) {
                    using T = std::remove_pointer_t<std::decay_t<decltype(p)>>;
                    if constexpr (std::is_same_v<T, ChoiceRef>) {
                        p.set((p.get() + 1) % static_cast<int>(p.names->size()));
                    } else if constexpr (std::is_same_v<T, std::string>) {
                        *p += "x";
                    } else {
                        *p = static_cast<T>(*p + 1);
                    }
                },
                f.bind(b));
            EXPECT_FALSE(a == b) << f.path;
        }
    }
}

// ---- the schema -------------------------------------------------------------------------------

TEST(Schema, EveryKeyNamesItsUnitOrWhatItCounts) {
    const std::map<std::string, std::string> unitSuffix = {{"mm", "_mm"},         {"px", "_px"},
                                                           {"deg", "_deg"},       {"ms", "_ms"},
                                                           {"s", "_s"},           {"Hz", "_hz"},
                                                           {"ppm", "_ppm"},       {"us", "_us"},
                                                           {"ns", "_ns"},         {"electrons", "_electrons"},
                                                           {"bits", "_bits"},     {"mm/m", "_mm_per_m"},
                                                           {"mm/s", "_mm_per_s"}, {"%", "_percent"},
                                                           {"MB", "_mb"}};
    const std::vector<std::string> dimensionless = {"_fraction", "_count", "_coefficient", "_exponent",
                                                    "_mode",     "_path",  "_file",        "_dir",
                                                    "_address",  "_id",    "_register"};
    const std::set<std::string> named = {"k1", "k2", "p1", "p2", "k3", "version", "seed", "level"};
    auto endsWith = [](const std::string& s, const std::string& tail) {
        return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
    };
    for (const SectionInfo& s : configSections()) {
        for (const FieldInfo& f : s.fields) {
            if (!f.unit.empty()) {
                ASSERT_TRUE(unitSuffix.count(f.unit))
                    << f.path << ": unit '" << f.unit << "' has no suffix rule";
                EXPECT_TRUE(endsWith(f.key, unitSuffix.at(f.unit))) << f.path;
            } else {
                const bool ok = named.count(f.key) ||
                                std::any_of(dimensionless.begin(), dimensionless.end(),
                                            [&](const std::string& t) { return endsWith(f.key, t); });
                EXPECT_TRUE(ok) << f.path << " is dimensionless but its name does not say what it is";
            }
            EXPECT_FALSE(f.description.empty()) << f.path;
        }
    }
}

TEST(Schema, DefaultsLieInTheirRanges) {
    for (const SectionInfo& s : configSections()) {
        Config c = defaultConfig();
        if (s.optional) s.create(c);
        for (const FieldInfo& f : s.fields) {
            if (f.type == ValueType::Choice) {
                const ChoiceRef v = std::get<ChoiceRef>(f.bind(c));
                EXPECT_GE(v.get(), 0) << f.path << ": its default is missing from its enum's names";
                EXPECT_EQ(*v.names, f.choices) << f.path;
                continue;
            }
            const double v = std::visit(
                [](const auto& p) -> double {
                    if constexpr (std::is_arithmetic_v<std::remove_pointer_t<std::decay_t<decltype(p)>>>) {
                        return static_cast<double>(*p);
                    } else {
                        return 0.0;
                    }
                },
                f.bind(c));
            EXPECT_TRUE(inRange(f, v)) << f.path << " default " << v << " outside " << formatRange(f);
        }
    }
}

TEST(Schema, PathsAreUniqueAndSceneSpecIsCovered) {
    std::set<std::string> paths;
    size_t synthetic = 0;
    for (const SectionInfo& s : configSections()) {
        for (const FieldInfo& f : s.fields) {
            EXPECT_TRUE(paths.insert(f.path).second) << f.path;
            if (f.path.rfind("synthetic.", 0) == 0) ++synthetic;
        }
    }
    // SceneSpec: 2 cameras x 17, bar 17, floor 7, steam 4, sensor 7, timing 7, shots 6 (+2
    // heights from station), seed 1; the board (4) comes from station.board.
    EXPECT_EQ(synthetic, 2u * 17 + 17 + 7 + 4 + 7 + 7 + 6 + 1);
}

// ---- the docs ----------------------------------------------------------------------------------

TEST(Docs, ConfigurationReferenceIsGeneratedFromTheSchema) {
    const std::string doc = readText(kSourceDir + "/docs/configuration.md");
    const size_t at = doc.find(kReferenceMarker);
    ASSERT_NE(at, std::string::npos) << "docs/configuration.md lacks the marker line";
    EXPECT_EQ(doc.substr(at), configReferenceMarkdown())
        << "docs/configuration.md is out of date; regenerate it with:\n"
           "  sed -i '/^<!-- Generated by/,$d' docs/configuration.md && "
           "build/tools/hotgauge print-config --reference >> docs/configuration.md";
}

// The hand-written part above the marker names every section of the schema (its table of
// sections), so a new section cannot go undescribed.
TEST(Docs, HandWrittenPartNamesEverySection) {
    const std::string doc = readText(kSourceDir + "/docs/configuration.md");
    const size_t at = doc.find(kReferenceMarker);
    ASSERT_NE(at, std::string::npos) << "docs/configuration.md lacks the marker line";
    const std::string written = doc.substr(0, at);
    for (const SectionInfo& s : configSections()) {
        if (!s.path.empty()) {
            EXPECT_NE(written.find("`" + s.path + "`"), std::string::npos) << s.path;
        }
    }
}

TEST(Docs, ReferenceListsEveryKeyAndRule) {
    const std::string md = configReferenceMarkdown();
    for (const SectionInfo& s : configSections()) {
        for (const FieldInfo& f : s.fields)
            EXPECT_NE(md.find("| `" + f.path + "` |"), std::string::npos) << f.path;
    }
    for (const RuleInfo& r : configRules()) EXPECT_NE(md.find(r.description), std::string::npos);
}

}  // namespace
}  // namespace hotgauge::config
