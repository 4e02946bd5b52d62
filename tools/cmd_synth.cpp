// `hotgauge synth` (placeholder until its implementation lands in this file).
#include <cstdio>

#include "tools/commands.h"

namespace hotgauge::tools {

int runSynth(const std::vector<std::string>&) {
    std::fprintf(stderr, "hotgauge synth: not built yet\n");
    return kExitFailure;
}

}  // namespace hotgauge::tools
