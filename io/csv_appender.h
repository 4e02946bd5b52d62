// A CSV file appended row by row, that survives restarts, full disks and its own growth: the
// daemon's measurement CSV (docs/formats.md) is one.
//
// - open() appends to an existing file with our header (a restart keeps the history), writes the
//   header to a new or empty file, sets a file of an earlier version of ours (its header a prefix
//   of ours: columns are only ever added at the end) aside as a rotation would, and refuses a
//   file with any other header rather than mix two formats in one file. A last row left
//   incomplete by a crash is cut off (it is not data).
// - A row is written whole or not at all: one write(2) of the complete line; when that writes
//   only part of it (the disk filled up in the middle), the part is cut off again, so the file
//   never holds half of one row joined to the next once space returns. Rows not written are
//   counted; the first failure and the recovery are logged once each.
// - Rotation: past maxBytes the file is renamed PATH.1 (PATH.1 to PATH.2, ...; the oldest beyond
//   keepCount removed) and a new PATH begins with the header.
//
// Thread-bound: open() and append() from one thread; rowsNotWritten() and writing() from any.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>

namespace hotgauge::io {

struct CsvAppenderOptions {
    std::int64_t maxBytes = 0;  // rotate when a row would take the file past this; 0 = never
    int keepCount = 10;         // rotated files kept (PATH.1 newest ... PATH.keepCount oldest)
};

class CsvAppender {
  public:
    CsvAppender() = default;
    ~CsvAppender();
    CsvAppender(const CsvAppender&) = delete;
    CsvAppender& operator=(const CsvAppender&) = delete;

    // `header` with its newline. "" or why not (naming the file and what to do).
    [[nodiscard]] std::string open(const std::string& path, const std::string& header,
                                   const CsvAppenderOptions& options = {});
    // One complete line, with its newline. False when it was not written (counted).
    bool append(const std::string& row);

    [[nodiscard]] std::int64_t rowsNotWritten() const {
        return rowsNotWritten_.load(std::memory_order_relaxed);
    }
    // False from a failed row until a row is written again.
    [[nodiscard]] bool writing() const { return writing_.load(std::memory_order_relaxed); }
    [[nodiscard]] const std::string& path() const { return path_; }

  private:
    [[nodiscard]] std::string openFile();
    [[nodiscard]] bool writeWhole(const std::string& line);
    // PATH to PATH.1 (PATH.1 to PATH.2, ...; the oldest beyond keepCount removed). "" or why not.
    [[nodiscard]] std::string shiftFiles();
    void rotate();
    void failed(int err);

    std::string path_, header_;
    CsvAppenderOptions opt_;
    int fd_ = -1;
    bool regular_ = false;          // a regular file (else a pipe or device: no header check, no rotation)
    bool headerWritten_ = false;    // else it goes before the next row
    bool tornBytes_ = false;        // part of a failed row could not be cut off (done before the next write)
    std::int64_t sizeBytes_ = 0;    // the file's size after the last whole row
    std::int64_t failedSince_ = 0;  // rows not written in the current failure
    int failedErrno_ = 0;           // why the last of them was not
    bool rotateFailed_ = false;
    std::atomic<std::int64_t> rowsNotWritten_{0};
    std::atomic<bool> writing_{true};
};

}  // namespace hotgauge::io
