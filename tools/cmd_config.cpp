// `hotgauge check-config` and `hotgauge print-config`: validate (with what it names) or show a configuration.
#include <arpa/inet.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "common/args.h"
#include "config/calibration_file.h"
#include "config/config.h"
#include "io/replay_source.h"
#include "io/srf_model.h"
#include "tools/commands.h"

namespace hotgauge::tools {

namespace {

// The systemd drop-ins of the installed unit (systemd/hotgauged.service), where the low-port one goes.
constexpr const char* kUnitDropInDir = "/etc/systemd/system/hotgauged.service.d";

// One finding of check-config: "FILE: key.path: what" on stderr. Problems fail the check (the
// daemon would refuse to start), notes do not.
struct Findings {
    std::string file;
    int problems = 0;
    void problem(const std::string& key, const std::string& what) {
        std::fprintf(stderr, "%s: %s: %s\n", file.c_str(), key.c_str(), what.c_str());
        ++problems;
    }
    void note(const std::string& key, const std::string& what) const {
        std::fprintf(stderr, "%s: %s: note: %s\n", file.c_str(), key.c_str(), what.c_str());
    }
};

// True when a drop-in in `dir` grants the unit CAP_NET_BIND_SERVICE (as low-port.conf.example does).
bool dropInGrantsLowPorts(const std::string& dir) {
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
        if (e.path().extension() != ".conf") continue;
        std::ifstream in(e.path());
        for (std::string line; std::getline(in, line);)
            if (line.rfind("AmbientCapabilities=", 0) == 0 &&
                line.find("CAP_NET_BIND_SERVICE") != std::string::npos)
                return true;
    }
    return false;
}

// plc.listen_address: a numeric address of this machine's kind (the server binds it as given), and a
// port below 1024 only with the drop-in that lets the unprivileged unit bind it.
void checkListenAddress(const config::Config& c, bool files, const std::string& unitDir, Findings& f) {
    const std::string& a = c.plc.listenAddress;
    if (a.empty()) return;  // no server; the config rules checked HOST:PORT otherwise
    const auto colon = a.rfind(':');
    std::string host = a.substr(0, colon);
    if (host.size() > 2 && host.front() == '[' && host.back() == ']') host = host.substr(1, host.size() - 2);
    const int port = std::atoi(a.c_str() + colon + 1);
    in6_addr v6{};
    in_addr v4{};
    if (inet_pton(AF_INET, host.c_str(), &v4) != 1 && inet_pton(AF_INET6, host.c_str(), &v6) != 1)
        f.problem(
            "plc.listen_address",
            "'" + host + "' is not a numeric IPv4 or IPv6 address (the server binds an address, not a name)");
    if (port >= 1024) return;
    const std::string how =
        "install the drop-in low-port.conf (share/doc/hotgauge/examples/low-port.conf.example, as " +
        std::string(kUnitDropInDir) + "/low-port.conf, then systemctl daemon-reload), or use a port >= 1024";
    const std::string what = "port " + std::to_string(port) +
                             " is below 1024: hotgauged.service runs unprivileged and cannot bind it";
    if (!files)
        f.note("plc.listen_address", what + " unless the unit has the low-port drop-in: " + how);
    else if (!dropInGrantsLowPorts(unitDir))
        f.problem("plc.listen_address",
                  what + " (no drop-in in " + unitDir + " grants CAP_NET_BIND_SERVICE): " + how);
}

// station.state_dir, where the daemon keeps the PLC's setpoints (when the config names one; else
// systemd's StateDirectory= makes it): a writable folder, or one the daemon can create. Looked at
// only: check-config creates and writes nothing.
void checkStateDir(const config::Config& c, Findings& f) {
    namespace fs = std::filesystem;
    const std::string& dir = c.station.stateDir;
    if (dir.empty()) return;
    std::error_code ec;
    std::string why;
    if (fs::exists(dir, ec)) {
        if (!fs::is_directory(dir, ec))
            why = dir + " is a file, not a folder";
        else if (::access(dir.c_str(), W_OK) != 0)
            why = dir + " cannot be written (" + std::strerror(errno) + ")";
    } else {
        fs::path parent = fs::path(dir).parent_path();
        while (!parent.empty() && !fs::exists(parent, ec)) parent = parent.parent_path();
        if (!parent.empty() && (!fs::is_directory(parent, ec) || ::access(parent.c_str(), W_OK) != 0))
            why = dir + " does not exist and cannot be made in " + parent.string();
    }
    if (why.empty()) return;
    if (c.station.stateDirMode == config::StateDirMode::Required)
        f.problem("station.state_dir", why +
                                           ": hotgauged would exit 73 (station.state_dir_mode: optional runs "
                                           "without keeping the PLC's setpoints)");
    else
        f.note("station.state_dir",
               why + ": the PLC's setpoints would apply without being kept over a restart");
}

// What the daemon reads at start: the calibration (and the live cameras' sizes against it), the
// edge model, the replayed recording, the CSV's folder.
void checkFiles(const config::Config& c, Findings& f) {
    namespace fs = std::filesystem;
    std::error_code ec;
    if (const std::string& path = c.station.calibrationFile; !path.empty()) {
        if (!fs::exists(path, ec)) {
            f.problem("station.calibration_file",
                      path + ": no such file (make it with 'hotgauge calibrate')");
        } else if (const config::CalibrationResult cal = config::loadCalibrationFile(path); !cal.ok()) {
            f.problem("station.calibration_file", cal.error);
        } else if (c.source.mode == config::CameraMode::V4l2) {
            for (Side side : {Side::Left, Side::Right}) {
                const cv::Size want = cal.calibration->camera(side).intrinsics.imageSize;
                const config::CameraConfig& cam = c.camera(side);
                if (cam.widthPx != want.width || cam.heightPx != want.height)
                    f.problem(std::string("cameras.") + sideName(side),
                              std::to_string(cam.widthPx) + "x" + std::to_string(cam.heightPx) + " but " +
                                  path + " is for " + std::to_string(want.width) + "x" +
                                  std::to_string(want.height) + " (wrong calibration file?)");
            }
        }
    }
    if (const std::string& path = c.measurement.srfModelFile; !path.empty()) {
        measure::MeasureOptions mo;
        if (const std::optional<Error> err = io::configureEdgeMap(path, mo))
            f.problem("measurement.srf_model_file", err->text);
    }
    if (c.source.mode == config::CameraMode::Replay && !c.source.replayDir.empty()) {
        io::FrameSourcePtr left, right;
        if (!fs::exists(c.source.replayDir, ec))
            f.problem("source.replay_dir", c.source.replayDir + ": no such folder");
        else if (const std::string err = io::openReplay({c.source.replayDir}, left, right); !err.empty())
            f.problem("source.replay_dir", err);
    }
    checkStateDir(c, f);
    if (const std::string& path = c.output.csvFile; !path.empty()) {
        const fs::path dir =
            fs::path(path).parent_path().empty() ? fs::path(".") : fs::path(path).parent_path();
        if (!fs::is_directory(dir, ec))
            f.problem("output.csv_file", dir.string() + ": no such folder");
        else if (::access(dir.c_str(), W_OK) != 0 &&
                 !(fs::exists(path, ec) && ::access(path.c_str(), W_OK) == 0))
            f.problem("output.csv_file", path + ": cannot be written here (" + std::strerror(errno) + ")");
    }
}

}  // namespace

int runCheckConfig(const std::vector<std::string>& args) {
    std::string file, unitDir = kUnitDropInDir;
    bool noFiles = false;
    ArgParser p("check-config", "check-config FILE [--no-files]",
                "Reads and validates a hotgauge configuration file (YAML) without starting or writing\n"
                "anything. Every key is checked: unknown or duplicate keys, wrong types, values outside\n"
                "their range, missing required keys, and the cross-field rules. The keys, units,\n"
                "defaults and ranges are listed in docs/configuration.md.\n"
                "Then what hotgauged checks at start that needs no camera: the files the config names\n"
                "exist and read as what they are (station.calibration_file, with the V4L2 cameras' sizes\n"
                "against it; measurement.srf_model_file; source.replay_dir in replay mode; the folder of\n"
                "output.csv_file is writable; station.state_dir, when given, is a writable folder or can\n"
                "be made), plc.listen_address is a numeric address, and a port below\n"
                "1024 is flagged unless the unit's drop-in (low-port.conf) lets hotgauged bind it.\n"
                "--no-files skips what depends on the machine (the files and the drop-in), for checking a\n"
                "config away from the machine it is for.",
                "On success prints 'FILE: ok' on stdout and exits 0. Otherwise prints one line per problem\n"
                "on stderr,\n"
                "  FILE:LINE:COLUMN: key.path: reason     (the file itself: the first error)\n"
                "  FILE: key.path: reason                 (what it names: every problem)\n"
                "and exits 78, also when FILE is missing or unreadable. A bad command line exits 64.");
    p.positional("FILE", &file, "the configuration file to check");
    p.flag("--no-files", &noFiles, "do not look at the files the config names, nor at the unit's drop-ins");
    p.text("--unit-dir", "DIR", &unitDir,
           std::string("where the unit's drop-ins are (default ") + kUnitDropInDir + ")");
    if (const int code = p.parse(args); code >= 0) return code;

    const config::ConfigResult result = config::loadConfigFile(file);
    if (!result.ok()) {
        std::fprintf(stderr, "%s\n", result.error.c_str());
        return kExitConfig;
    }
    const config::Config& c = *result.config;
    Findings f{file};
    if (c.station.calibrationFile.empty() && c.source.mode != config::CameraMode::Synthetic)
        f.problem("station.calibration_file",
                  std::string("empty, but camera_mode ") + config::choiceName(c.source.mode) +
                      " needs a calibration (hotgauged starts only with --calibration FILE)");
    checkListenAddress(c, !noFiles, unitDir, f);
    if (!noFiles) checkFiles(c, f);
    if (f.problems > 0) return kExitConfig;
    std::printf("%s: ok\n", file.c_str());
    return kExitOk;
}

int runPrintConfig(const std::vector<std::string>& args) {
    std::string file;
    bool reference = false;
    ArgParser p("print-config", "print-config [FILE]\n       hotgauge print-config --reference",
                "Prints the effective configuration as YAML: every key, with defaults filled in for the\n"
                "keys FILE leaves out, commented with unit, range and meaning. Without FILE prints the\n"
                "defaults. The output is itself a valid config file; config/hotgauge.yaml is made with\n"
                "  hotgauge print-config > config/hotgauge.yaml",
                "The reference part of docs/configuration.md is regenerated with\n"
                "  sed -i '/^<!-- Generated by/,$d' docs/configuration.md &&\n"
                "  hotgauge print-config --reference >> docs/configuration.md\n\n"
                "Exit codes: 0 ok, 64 bad command line, 78 FILE is not a valid configuration.");
    p.positional("FILE", &file, "the configuration file (optional)", false);
    p.flag("--reference", &reference, "print the markdown key reference of docs/configuration.md instead");
    if (const int code = p.parse(args); code >= 0) return code;

    if (reference) {
        if (!file.empty())
            return p.fail(kExitUsage, "--reference takes no FILE (see 'hotgauge print-config --help')");
        std::fputs(config::configReferenceMarkdown().c_str(), stdout);
        return kExitOk;
    }
    if (file.empty()) {
        std::fputs(config::renderConfigYaml(config::defaultConfig()).c_str(), stdout);
        return kExitOk;
    }
    const config::ConfigResult result = config::loadConfigFile(file);
    if (!result.ok()) {
        std::fprintf(stderr, "%s\n", result.error.c_str());
        return kExitConfig;
    }
    std::fputs(config::renderConfigYaml(*result.config).c_str(), stdout);
    return kExitOk;
}

}  // namespace hotgauge::tools
