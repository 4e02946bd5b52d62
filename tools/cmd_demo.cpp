// `hotgauge demo` (placeholder until its implementation lands in this file).
#include <cstdio>

#include "tools/commands.h"

namespace hotgauge::tools {

int runDemo(const std::vector<std::string>&) {
    std::fprintf(stderr, "hotgauge demo: not built yet\n");
    return kExitFailure;
}

}  // namespace hotgauge::tools
