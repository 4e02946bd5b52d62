// `hotgauge calibrate` (placeholder until its implementation lands in this file).
#include <cstdio>

#include "tools/commands.h"

namespace hotgauge::tools {

int runCalibrate(const std::vector<std::string>&) {
    std::fprintf(stderr, "hotgauge calibrate: not built yet\n");
    return kExitFailure;
}

}  // namespace hotgauge::tools
