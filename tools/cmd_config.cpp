// `hotgauge check-config` and `hotgauge print-config` (placeholder until config/ lands).
#include <cstdio>

#include "tools/commands.h"

namespace hotgauge::tools {

int runCheckConfig(const std::vector<std::string>&) {
    std::fprintf(stderr, "hotgauge check-config: not built yet\n");
    return kExitFailure;
}

int runPrintConfig(const std::vector<std::string>&) {
    std::fprintf(stderr, "hotgauge print-config: not built yet\n");
    return kExitFailure;
}

}  // namespace hotgauge::tools
