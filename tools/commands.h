// Subcommands of the offline tool `hotgauge`; each lives in its own tools/cmd_*.cpp.
#pragma once

#include <string>
#include <vector>

#include "common/args.h"
#include "common/exit_codes.h"

namespace hotgauge::tools {

// The subcommands use the shared parser and exit codes (common/) by their plain names.
using cli::ArgParser;
using cli::exitCodesHelp;
using cli::kExitCantCreat;
using cli::kExitConfig;
using cli::kExitDataErr;
using cli::kExitFailure;
using cli::kExitNoInput;
using cli::kExitOk;
using cli::kExitUsage;
using cli::unusableInputKind;

struct Command {
    const char* name;
    const char* summary;                               // one line for `hotgauge --help`
    int (*run)(const std::vector<std::string>& args);  // args after the subcommand name
};

int runSynth(const std::vector<std::string>& args);
int runCalibrate(const std::vector<std::string>& args);
int runCheckConfig(const std::vector<std::string>& args);
int runPrintConfig(const std::vector<std::string>& args);
int runMeasure(const std::vector<std::string>& args);
int runDemo(const std::vector<std::string>& args);
int runFuse(const std::vector<std::string>& args);
int runMetrics(const std::vector<std::string>& args);
int runEvaluate(const std::vector<std::string>& args);
int runWatch(const std::vector<std::string>& args);

}  // namespace hotgauge::tools
