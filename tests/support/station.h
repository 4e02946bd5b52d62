// The small rendered measuring station the tool and daemon tests share (tests/support/render_station):
// under ctest the fixture `station` renders it once per run and HOTGAUGE_TEST_STATION names it; a
// test binary run by hand renders its own, once per process, with the same script.
//
//   <station>/shots/, recording/, cal.yaml  the demo scene at 1352x760, 8 frames, calibrated
//   <station>/dropping/recording/           the same cameras dropping 15 % of frames (6 frames)
//   <station>/turned_board/shots/, scene.yaml  shots of off-centre principal points, a turned board
//
// Tests never change it: each copies what it damages or writes next to into its own folder.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "tests/support/tool_run.h"

namespace hotgauge::testsupport {

// The station's folder; empty after a failed test assertion when it cannot be had.
inline std::string station() {
    namespace fs = std::filesystem;
    if (const char* shared = std::getenv("HOTGAUGE_TEST_STATION")) {
        if (!fs::exists(fs::path(shared) / "ready")) {
            ADD_FAILURE()
                << "HOTGAUGE_TEST_STATION=" << shared
                << " has no rendered station: the ctest fixture `render_station` failed or did not run";
            return "";
        }
        return shared;
    }
    // Rendered by this process: removed again when it exits.
    struct Own {
        std::string dir = ::testing::TempDir() + "hotgauge_station_" + std::to_string(::getpid());
        bool ok = false;
        Own() {
            const ToolRun r = runCommand(quote(kSourceDir + "/tests/support/render_station") + " " +
                                         quote(HOTGAUGE_TOOL) + " " + quote(dir));
            ok = r.exitCode == 0;
            if (!ok) ADD_FAILURE() << "rendering the test station failed:\n" << r.err;
        }
        ~Own() { std::filesystem::remove_all(dir); }
    };
    static const Own own;
    return own.ok ? own.dir : std::string();
}

// Copies `part` of the station (a file or folder, e.g. "recording") to `to`; false after a failure.
inline bool copyFromStation(const std::string& part, const std::string& to) {
    namespace fs = std::filesystem;
    const std::string from = station();
    if (from.empty()) return false;
    std::error_code ec;
    fs::create_directories(fs::path(to).parent_path(), ec);
    if (!ec)
        fs::copy(fs::path(from) / part, to,
                 fs::copy_options::recursive | fs::copy_options::overwrite_existing, ec);
    if (ec) ADD_FAILURE() << "copying " << part << " of the test station to " << to << ": " << ec.message();
    return !ec;
}

// A replay of the station in `dir`, a copy of its own: the station's `recording` ("recording", or
// "dropping/recording" for the cameras that drop frames) as dir/recording and the calibration as
// dir/cal.yaml; false after a failure.
inline bool copyReplayFromStation(const std::string& dir, const std::string& recording = "recording") {
    return copyFromStation(recording, dir + "/recording") && copyFromStation("cal.yaml", dir + "/cal.yaml");
}

}  // namespace hotgauge::testsupport
