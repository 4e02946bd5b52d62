// The appended CSV file: header check at open, whole rows only, counted failures, rotation.
#include "io/csv_appender.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <vector>

#include "io/log.h"

namespace hotgauge::io {
namespace {

// What an errno means for someone looking at the disk.
const char* errnoHint(int err) {
    switch (err) {
        case ENOSPC:
            return "disk full";
        case EDQUOT:
            return "disk quota exceeded";
        case EFBIG:
            return "file size limit reached";
        default:
            return "write error";
    }
}

// The printable start of a line, for a message quoting a file's content.
std::string quoted(const std::string& s) {
    std::string out;
    for (char c : s.substr(0, 80)) out += (c >= 32 && c < 127) ? c : '?';
    return "'" + out + (s.size() > 80 ? "...'" : "'");
}

std::string readPrefix(int fd, size_t n) {
    std::string s(n, '\0');
    const ssize_t got = ::pread(fd, s.data(), n, 0);
    s.resize(got > 0 ? static_cast<size_t>(got) : 0);
    return s;
}

// Offset just past the last newline (0 if none).
std::int64_t endOfLastLine(int fd, std::int64_t size) {
    std::vector<char> buf(4096);
    for (std::int64_t end = size; end > 0;) {
        const std::int64_t from = std::max<std::int64_t>(0, end - static_cast<std::int64_t>(buf.size()));
        const ssize_t got = ::pread(fd, buf.data(), static_cast<size_t>(end - from), from);
        if (got <= 0) return 0;
        for (ssize_t i = got - 1; i >= 0; --i)
            if (buf[static_cast<size_t>(i)] == '\n') return from + i + 1;
        end = from;
    }
    return 0;
}

}  // namespace

CsvAppender::~CsvAppender() {
    if (fd_ >= 0) ::close(fd_);
}

std::string CsvAppender::open(const std::string& path, const std::string& header,
                              const CsvAppenderOptions& options) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
    path_ = path;
    header_ = header;
    opt_ = options;
    return openFile();
}

std::string CsvAppender::openFile() {
    const int fd = ::open(path_.c_str(), O_RDWR | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) return path_ + ": cannot open the CSV for appending: " + std::strerror(errno);
    struct stat st {};
    if (::fstat(fd, &st) != 0) {
        const int err = errno;
        ::close(fd);
        return path_ + ": " + std::strerror(err);
    }
    regular_ = S_ISREG(st.st_mode);
    std::int64_t size = regular_ ? static_cast<std::int64_t>(st.st_size) : 0;
    if (size > 0) {
        const std::string head =
            readPrefix(fd, std::min<size_t>(static_cast<size_t>(size), header_.size() + 4096));
        const size_t eol = head.find('\n');
        const std::string first = head.substr(0, eol);
        const std::string ours = header_.substr(0, header_.size() - 1);
        if (eol == std::string::npos && ours.rfind(head, 0) == 0) {
            size = 0;  // an incomplete header of ours, nothing after it: start the file again
        } else if (first != ours && ours.rfind(first + ",", 0) == 0) {
            // Our own file of an earlier version (the header only gains columns at its end): set
            // aside as a rotation would, so an upgrade neither mixes formats nor stops the service.
            ::close(fd);
            const std::string lacks = ours.substr(first.size() + 1);
            if (std::string err = shiftFiles(); !err.empty())
                return path_ + ": written by an earlier version (its header lacks the columns " + lacks +
                       ") and cannot be set aside (" + err + "): move it away or name another file";
            moduleLogger("output")->warn(
                "{}: written by an earlier version (its header lacks the columns {}): moved to {}.1, a new "
                "file begun",
                path_, lacks, path_);
            return openFile();
        } else if (first != ours) {
            ::close(fd);
            return path_ + ": its first line is not the header this program writes (docs/formats.md): " +
                   quoted(first) + "; appending would mix two formats in one file: move it away (e.g. mv " +
                   path_ + " " + path_ + ".old) or name another file";
        } else if (const std::int64_t end = endOfLastLine(fd, size); end < size) {
            // A row cut short by a crash of an earlier run: not data, and the next row would join it.
            moduleLogger("output")->warn(
                "{}: cut off an incomplete last row ({} bytes) left by an earlier run", path_, size - end);
            size = end;
        }
        if (size != static_cast<std::int64_t>(st.st_size) && ::ftruncate(fd, size) != 0) {
            const int err = errno;
            ::close(fd);
            return path_ + ": cannot cut off an incomplete last line: " + std::strerror(err);
        }
    }
    fd_ = fd;
    sizeBytes_ = size;
    headerWritten_ = size > 0;
    // A header that cannot be written now (disk full at start) goes before the first row written.
    if (!headerWritten_ && writeWhole(header_)) headerWritten_ = true;
    return {};
}

bool CsvAppender::append(const std::string& row) {
    if (fd_ < 0) {  // a new file after rotating could not be made
        failed(EBADF);
        return false;
    }
    if (regular_ && opt_.maxBytes > 0 && !rotateFailed_ &&
        sizeBytes_ > static_cast<std::int64_t>(header_.size()) &&
        sizeBytes_ + static_cast<std::int64_t>(row.size()) > opt_.maxBytes)
        rotate();
    if (!writeWhole(headerWritten_ ? row : header_ + row)) {
        failed(errno);
        return false;
    }
    headerWritten_ = true;
    if (!writing_.load()) {
        writing_.store(true);
        moduleLogger("output")->info("{}: writing again; could not write {} rows while it failed ({})", path_,
                                     failedSince_, errnoHint(failedErrno_));
        failedSince_ = 0;
    }
    return true;
}

bool CsvAppender::writeWhole(const std::string& line) {
    // A part of a row left by an earlier failure whose cut-off failed too: cut it off first.
    if (tornBytes_ && regular_) {
        if (::ftruncate(fd_, sizeBytes_) != 0) return false;
        tornBytes_ = false;
    }
    size_t done = 0;
    while (done < line.size()) {
        const ssize_t n = ::write(fd_, line.data() + done, line.size() - done);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) {
            const int err = n < 0 ? errno : ENOSPC;
            // Part of the line is in the file: cut it off, so no half row joins the next one.
            if (done > 0 && regular_ && ::ftruncate(fd_, sizeBytes_) != 0) tornBytes_ = true;
            errno = err;
            return false;
        }
        done += static_cast<size_t>(n);
    }
    sizeBytes_ += static_cast<std::int64_t>(line.size());
    return true;
}

void CsvAppender::failed(int err) {
    rowsNotWritten_.fetch_add(1, std::memory_order_relaxed);
    ++failedSince_;
    failedErrno_ = err;
    if (writing_.exchange(false))
        moduleLogger("output")->error(
            "{}: could not write rows: {} ({}); counting the rows not written until it "
            "can write again",
            path_, std::strerror(err), errnoHint(err));
}

std::string CsvAppender::shiftFiles() {
    auto numbered = [this](int i) { return path_ + "." + std::to_string(i); };
    const int keep = std::max(1, opt_.keepCount);
    ::unlink(numbered(keep).c_str());
    for (int i = keep - 1; i >= 1; --i) ::rename(numbered(i).c_str(), numbered(i + 1).c_str());
    if (::rename(path_.c_str(), numbered(1).c_str()) != 0)
        return "cannot rename it to " + numbered(1) + ": " + std::strerror(errno);
    return {};
}

void CsvAppender::rotate() {
    auto log = moduleLogger("output");
    if (std::string err = shiftFiles(); !err.empty()) {
        // Said once; the rows go on into the file as it is (growing past its limit, losing nothing).
        rotateFailed_ = true;
        log->error("{}: {}; appending to it past output.csv_max_mb", path_, err);
        return;
    }
    ::close(fd_);
    fd_ = -1;
    if (std::string err = openFile(); !err.empty()) {
        rotateFailed_ = true;
        log->error("after rotating: {}", err);
        return;
    }
    log->info("{}: rotated (the previous file is {}.1, {} kept)", path_, path_, opt_.keepCount);
}

}  // namespace hotgauge::io
