// FFTW wisdom file for the tools: read at start, written back after planning.
#include "tools/fft_wisdom.h"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/fusion/fft_fusion.h"
#include "io/atomic_file.h"

namespace hotgauge::tools {

std::string wisdomPath(const std::string& option) {
    if (!option.empty()) return option;
    if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x)
        return std::string(x) + "/hotgauge/fftw-wisdom";
    if (const char* h = std::getenv("HOME"); h && *h) return std::string(h) + "/.cache/hotgauge/fftw-wisdom";
    return {};
}

void loadWisdom(const std::string& path) {
    if (path.empty()) return;
    std::ifstream in(path);
    if (!in) return;
    std::ostringstream s;
    s << in.rdbuf();
    if (!fusion::importFftWisdom(s.str()))
        std::fprintf(stderr, "hotgauge: ignoring %s: not FFTW wisdom (it will be rewritten)\n", path.c_str());
}

void saveWisdom(const std::string& path) {
    if (path.empty()) return;
    std::error_code ec;
    std::filesystem::create_directories(std::filesystem::path(path).parent_path(), ec);
    if (const std::string err = io::writeFileAtomically(path, fusion::exportFftWisdom()); !err.empty())
        std::fprintf(stderr, "hotgauge: cannot store FFTW wisdom: %s\n", err.c_str());
}

}  // namespace hotgauge::tools
