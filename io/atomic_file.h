// Atomic file replacement: write a temporary beside the target, fsync, rename, fsync the folder.
#pragma once

#include <string>

namespace hotgauge::io {

// Replaces `path` with `contents` so that a reader (or a crash) sees either the old file or the
// complete new one, never a mix. Returns an empty string on success, else a message naming the
// path and the failing step.
[[nodiscard]] std::string writeFileAtomically(const std::string& path, const std::string& contents);

// Reads a whole file. Returns false and fills `error` when it cannot.
[[nodiscard]] bool readWholeFile(const std::string& path, std::string& contents, std::string& error);

}  // namespace hotgauge::io
