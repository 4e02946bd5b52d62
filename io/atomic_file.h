// Atomic file replacement: write a temporary beside the target, fsync, rename, fsync the folder.
#pragma once

#include <string>
#include <vector>

namespace hotgauge::io {

// Replaces `path` with `contents` so that a reader (or a crash) sees either the old file or the
// complete new one, never a mix. Returns an empty string on success, else a message naming the
// path and the failing step.
[[nodiscard]] std::string writeFileAtomically(const std::string& path, const std::string& contents);

// Reads a whole file. Returns false and fills `error` when it cannot.
[[nodiscard]] bool readWholeFile(const std::string& path, std::string& contents, std::string& error);

// A folder the daemon must write in (the state dir), checked at start: made when missing, then it
// must be a directory in which a file can be created, written, synced and removed. Returns "" or
// what is wrong with it and what to do.
[[nodiscard]] std::string checkWritableDirectory(const std::string& dir);

// The temporaries writeFileAtomically leaves for `path` when its process is killed mid-write
// (`path.tmp.PID`), removed unless PID is this process. Returns the names removed.
std::vector<std::string> removeStaleTemporaries(const std::string& path);

// A damaged `path` moved aside as `path.bad.N`, N one above the highest there (so an older one
// is never overwritten), keeping the newest `keep` of them. Returns the new name, or "" and why.
[[nodiscard]] std::string moveAside(const std::string& path, int keep, std::string& error);

}  // namespace hotgauge::io
