// Where the tools keep FFTW wisdom (core/fusion exposes it only as text) and how they load it.
#pragma once

#include <string>

namespace hotgauge::tools {

// --wisdom FILE when given, else $XDG_CACHE_HOME/hotgauge/fftw-wisdom, else
// ~/.cache/hotgauge/fftw-wisdom; "" when none of these can be formed.
[[nodiscard]] std::string wisdomPath(const std::string& option);
// Imports the file when it exists (a broken file is ignored: FFTW plans afresh).
void loadWisdom(const std::string& path);
// Stores the current wisdom atomically; a failure is only reported (start-up stays possible).
void saveWisdom(const std::string& path);

}  // namespace hotgauge::tools
