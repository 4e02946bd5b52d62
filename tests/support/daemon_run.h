// Running the built hotgauged from a test: its config in the test's folder, its arguments for a
// replay of the station (tests/support/station.h), and the process, killed when the test is done.
#pragma once

#include <fstream>
#include <string>
#include <vector>

#include "tests/support/child_process.h"

namespace hotgauge::testsupport {

// A config for hotgauged with its state under dir/state and `extra` lines; returns `path`.
inline std::string writeDaemonConfig(const std::string& path, const std::string& dir,
                                     const std::string& extra = "") {
    std::ofstream(path) << "version: 1\nstation: {state_dir: " << dir << "/state}\n" << extra;
    return path;
}

// The replay in `dir` (copyReplayFromStation) looping at its recorded pace, a live-like source,
// with `config`; the registers on 127.0.0.1:port.
inline std::vector<std::string> replayDaemonArgs(const std::string& dir, int port,
                                                 const std::string& config) {
    return {"--config",        config,          "--calibration",
            dir + "/cal.yaml", "--replay",      dir + "/recording",
            "--loop",          "--modbus-bind", "127.0.0.1:" + std::to_string(port)};
}

// hotgauged (HOTGAUGE_DAEMON) with `args`.
struct DaemonChild : ChildProcess {
    // stdout to /dev/null, stderr to `errPath`; `env` before the test's own environment.
    DaemonChild(const std::vector<std::string>& args, const std::vector<std::string>& env,
                const std::string& errPath)
        : ChildProcess(withDaemon(args), streamsTo("/dev/null", errPath), env) {}
    // The standard streams as `setup` leaves them.
    DaemonChild(const std::vector<std::string>& args, const Setup& setup)
        : ChildProcess(withDaemon(args), setup) {}

    static std::vector<std::string> withDaemon(std::vector<std::string> args) {
        args.insert(args.begin(), HOTGAUGE_DAEMON);
        return args;
    }
};

}  // namespace hotgauge::testsupport
