// Entry point of `hotgauge`, the offline tool: dispatches to one subcommand.
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "io/process_setup.h"
#include "tools/commands.h"

namespace {

using hotgauge::tools::Command;

const Command kCommands[] = {
    {"synth", "render a synthetic dual-camera recording and calibration shots with ground truth",
     hotgauge::tools::runSynth},
    {"calibrate", "calibrate both cameras and the low/high boards from a shots folder",
     hotgauge::tools::runCalibrate},
    {"measure", "measure every frame pair of a recording into a CSV of diameters",
     hotgauge::tools::runMeasure},
    {"check-config", "validate a configuration file without side effects", hotgauge::tools::runCheckConfig},
    {"print-config", "print the effective configuration with every default filled in",
     hotgauge::tools::runPrintConfig},
    {"demo", "render the embedded demo scene, calibrate and measure it", hotgauge::tools::runDemo},
    {"fuse", "fuse two registered images (fft, dwt2, dwt4, dwt16)", hotgauge::tools::runFuse},
    {"metrics", "no-reference fusion metrics (EN SD SF AG MI FMI SCD) of a fused image",
     hotgauge::tools::runMetrics},
    {"evaluate", "fusion study on a recording: every method, every metric, timings, report",
     hotgauge::tools::runEvaluate},
    {"watch", "live view of a running gauge: diameter, tolerance band, trend, alarms (polls Modbus)",
     hotgauge::tools::runWatch},
};

void printUsage(std::FILE* out) {
    std::fprintf(out,
                 "hotgauge - offline tool of the hotgauge hot-bar diameter gauge\n\n"
                 "usage: hotgauge COMMAND [OPTIONS]\n"
                 "       hotgauge COMMAND --help   (options of one command)\n"
                 "       hotgauge --version\n\n"
                 "commands:\n");
    for (const Command& c : kCommands) std::fprintf(out, "  %-14s %s\n", c.name, c.summary);
    std::fprintf(out, "\n%s\n", hotgauge::tools::exitCodesHelp().c_str());
}

}  // namespace

int main(int argc, char** argv) {
    // An output file opened on a closed fd 1 would receive what the tool prints (io/process_setup.h).
    // SIGPIPE keeps its default here: `hotgauge print-config | head` ends quietly, as a filter should.
    (void)hotgauge::io::openDevNullOnClosedStdFds();
    if (argc < 2) {
        printUsage(stderr);
        return hotgauge::tools::kExitUsage;
    }
    const std::string name = argv[1];
    if (name == "--help" || name == "-h" || name == "help") {
        printUsage(stdout);
        return hotgauge::tools::kExitOk;
    }
    if (name == "--version") {
        std::printf("hotgauge %s\n", HOTGAUGE_VERSION);
        return hotgauge::tools::kExitOk;
    }
    for (const Command& c : kCommands) {
        if (name == c.name) return c.run(std::vector<std::string>(argv + 2, argv + argc));
    }
    std::fprintf(stderr, "hotgauge: unknown command '%s'; run 'hotgauge --help' for the list\n",
                 name.c_str());
    return hotgauge::tools::kExitUsage;
}
