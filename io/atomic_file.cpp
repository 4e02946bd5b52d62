// Atomic file replacement (temp + fsync + rename + fsync of the directory) and whole-file reads.
#include "io/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace hotgauge::io {

namespace {

std::string directoryOf(const std::string& path) {
    const auto slash = path.find_last_of('/');
    if (slash == std::string::npos) return ".";
    if (slash == 0) return "/";
    return path.substr(0, slash);
}

std::string errnoText() { return std::strerror(errno); }

}  // namespace

std::string writeFileAtomically(const std::string& path, const std::string& contents) {
    const std::string tmp = path + ".tmp." + std::to_string(::getpid());
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) return "cannot create " + tmp + ": " + errnoText();
    size_t done = 0;
    while (done < contents.size()) {
        const ssize_t n = ::write(fd, contents.data() + done, contents.size() - done);
        if (n < 0) {
            if (errno == EINTR) continue;
            const std::string err = "cannot write " + tmp + ": " + errnoText();
            ::close(fd);
            ::unlink(tmp.c_str());
            return err;
        }
        done += static_cast<size_t>(n);
    }
    if (::fsync(fd) != 0) {
        const std::string err = "cannot fsync " + tmp + ": " + errnoText();
        ::close(fd);
        ::unlink(tmp.c_str());
        return err;
    }
    if (::close(fd) != 0) {
        const std::string err = "cannot close " + tmp + ": " + errnoText();
        ::unlink(tmp.c_str());
        return err;
    }
    if (::rename(tmp.c_str(), path.c_str()) != 0) {
        const std::string err = "cannot rename " + tmp + " to " + path + ": " + errnoText();
        ::unlink(tmp.c_str());
        return err;
    }
    // The rename is durable only once the directory entry is on disk.
    const int dfd = ::open(directoryOf(path).c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dfd >= 0) {
        ::fsync(dfd);
        ::close(dfd);
    }
    return {};
}

bool readWholeFile(const std::string& path, std::string& contents, std::string& error) {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        error = "cannot open " + path + ": " + errnoText();
        return false;
    }
    std::ostringstream ss;
    ss << in.rdbuf();
    if (in.bad()) {
        error = "cannot read " + path;
        return false;
    }
    contents = ss.str();
    return true;
}

namespace {

// The N of `name` when it is `prefix` followed by digits only, else -1.
long numberAfter(const std::string& name, const std::string& prefix) {
    if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) return -1;
    const std::string tail = name.substr(prefix.size());
    if (tail.size() > 9 || tail.find_first_not_of("0123456789") != std::string::npos) return -1;
    return std::stol(tail);
}

std::string fileNameOf(const std::string& path) {
    const auto slash = path.find_last_of('/');
    return slash == std::string::npos ? path : path.substr(slash + 1);
}

}  // namespace

std::string checkWritableDirectory(const std::string& dir) {
    namespace fs = std::filesystem;
    std::error_code ec;
    const fs::file_status st = fs::status(dir, ec);
    if (!fs::exists(st)) {
        if (!fs::create_directories(dir, ec) && ec)
            return "cannot create the folder " + dir + ": " + ec.message() +
                   " (create it for the service's user, or set station.state_dir)";
    } else if (!fs::is_directory(st)) {
        return dir + " is not a folder (it is a file): remove it or set station.state_dir to a folder";
    }
    // Permissions say little (read-only mounts, ACLs, a full disk): try what the saves will do.
    const std::string probe = dir + "/.hotgauge-probe." + std::to_string(::getpid());
    if (std::string err = writeFileAtomically(probe, "probe\n"); !err.empty())
        return "cannot write in " + dir + ": " + err +
               " (make it writable for the service's user, or set station.state_dir)";
    if (::unlink(probe.c_str()) != 0) return "cannot remove " + probe + ": " + errnoText();
    return {};
}

std::vector<std::string> removeStaleTemporaries(const std::string& path) {
    namespace fs = std::filesystem;
    std::vector<std::string> removed;
    const std::string prefix = fileNameOf(path) + ".tmp.";
    std::error_code ec;
    for (const fs::directory_entry& e : fs::directory_iterator(directoryOf(path), ec)) {
        const std::string name = e.path().filename().string();
        const long pid = numberAfter(name, prefix);
        if (pid < 0 || pid == ::getpid()) continue;
        if (fs::remove(e.path(), ec)) removed.push_back(e.path().string());
    }
    return removed;
}

std::string moveAside(const std::string& path, int keep, std::string& error) {
    namespace fs = std::filesystem;
    const std::string prefix = fileNameOf(path) + ".bad.";
    std::vector<long> numbers;
    std::error_code ec;
    for (const fs::directory_entry& e : fs::directory_iterator(directoryOf(path), ec))
        if (const long n = numberAfter(e.path().filename().string(), prefix); n >= 0) numbers.push_back(n);
    std::sort(numbers.begin(), numbers.end());
    const long next = numbers.empty() ? 1 : numbers.back() + 1;
    const std::string aside = path + ".bad." + std::to_string(next);
    if (::rename(path.c_str(), aside.c_str()) != 0) {
        error = "cannot rename " + path + " to " + aside + ": " + errnoText();
        return {};
    }
    numbers.push_back(next);
    // Bounded: a file damaged at every start must not fill the disk with copies.
    for (size_t i = 0; i + static_cast<size_t>(std::max(keep, 1)) < numbers.size(); ++i)
        fs::remove(path + ".bad." + std::to_string(numbers[i]), ec);
    return aside;
}

}  // namespace hotgauge::io
