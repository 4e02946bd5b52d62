// The exit codes of both programs, hotgauge and hotgauged: one table (docs/operations.md, "Exit codes").
#pragma once

#include <filesystem>
#include <string>

#include "core/error.h"

namespace hotgauge::cli {

// sysexits.h values where one fits. The unit's RestartPreventExitStatus= lists the codes that a
// restart cannot cure (restartMayCure false below: 64 65 78; systemd/hotgauged.service, tested).
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;     // the work itself failed (board not found, ...)
inline constexpr int kExitUsage = 64;      // EX_USAGE: bad command line
inline constexpr int kExitDataErr = 65;    // EX_DATAERR: an input is there but corrupt or unusable
inline constexpr int kExitNoInput = 66;    // EX_NOINPUT: an input named on the command line is missing
inline constexpr int kExitCantCreat = 73;  // EX_CANTCREAT: an output cannot be written
inline constexpr int kExitConfig = 78;     // EX_CONFIG: bad configuration, or one that names a missing file

struct ExitCode {
    int code;
    const char* meaning;
    // Whether systemd should start the daemon again after it (Restart=on-failure): not for what only
    // an edit of the config, the command line or a file cures (RestartPreventExitStatus=).
    bool restartMayCure;
};

// The table both --help texts print (exitCodesHelp) and docs/operations.md repeats with what to do.
inline constexpr ExitCode kExitCodes[] = {
    {kExitOk, "ok (the daemon: stopped cleanly, or a replay measured to its end)", false},
    {kExitFailure, "the work failed (no board found, too few views, the gauge unreachable, ...)", true},
    {kExitUsage, "bad command line", false},
    {kExitDataErr, "an input is corrupt or unusable (an image, a recording, a calibration file)", false},
    {kExitNoInput, "an input named on the command line is missing", true},
    {kExitCantCreat, "an output cannot be written", true},
    {kExitConfig, "bad configuration, or a file the configuration names is missing", false},
};

// "exit codes (hotgauge and hotgauged alike; docs/operations.md):\n   0  ok ...\n" for an epilog.
inline std::string exitCodesHelp() {
    std::string s = "exit codes (hotgauge and hotgauged alike; docs/operations.md):";
    for (const ExitCode& e : kExitCodes) {
        const std::string code = std::to_string(e.code);
        s += "\n  " + std::string(3 - code.size(), ' ') + code + "  " + e.meaning;
    }
    return s;
}

// The one mapping from an error's kind to the exit code it ends a program with.
[[nodiscard]] constexpr int exitCode(ErrorKind kind) {
    switch (kind) {
        case ErrorKind::Failure:
            return kExitFailure;
        case ErrorKind::Usage:
            return kExitUsage;
        case ErrorKind::Config:
            return kExitConfig;
        case ErrorKind::NoInput:
            return kExitNoInput;
        case ErrorKind::Data:
            return kExitDataErr;
        case ErrorKind::CantCreate:
            return kExitCantCreat;
    }
    return kExitFailure;  // not reached: -Wswitch names a kind missing above
}

// For an input file that cannot be used: NoInput (66) when it is not there, Data (65) when it is
// but cannot be read.
inline ErrorKind unusableInputKind(const std::string& path) {
    std::error_code ec;
    return std::filesystem::exists(path, ec) ? ErrorKind::Data : ErrorKind::NoInput;
}

}  // namespace hotgauge::cli
