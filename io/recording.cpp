// Recording and calibration-shot folders: PNG sequences or videos, timestamp and truth CSVs.
#include "io/recording.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <sstream>

#include "io/atomic_file.h"

namespace hotgauge::io {

namespace fs = std::filesystem;

namespace {

constexpr const char* kTimestampsHeader = "index,timestamp_ns";
constexpr const char* kTruthHeader = "index,timestamp_ns,diameter_mm,axis_x_mm,axis_y_mm,axis_z_mm,present";

std::string timestampsPath(const std::string& dir, Side side) {
    return dir + "/" + sideName(side) + "_timestamps.csv";
}

// The image formats docs/formats.md lists, each in lower and upper case as cameras' software
// writes either (a named file is looked for in these; a folder's files match in any case).
constexpr const char* kImageExtensions[] = {".png", ".jpg", ".jpeg", ".tif", ".tiff", ".bmp", ".pgm",
                                            ".PNG", ".JPG", ".JPEG", ".TIF", ".TIFF", ".BMP", ".PGM"};

bool hasImageExtension(const fs::path& p) {
    std::string ext = p.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
    return std::any_of(std::begin(kImageExtensions), std::end(kImageExtensions),
                       [&](const char* e) { return ext == e; });
}

// True for a .png file that does not end with the IEND chunk every complete PNG ends with.
bool isTruncatedPng(const std::string& path) {
    std::string ext = fs::path(path).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
    if (ext != ".png") return false;
    static constexpr unsigned char kEnd[12] = {0, 0, 0, 0, 'I', 'E', 'N', 'D', 0xAE, 0x42, 0x60, 0x82};
    std::ifstream in(path, std::ios::binary);
    unsigned char tail[12] = {};
    if (!in.seekg(-12, std::ios::end) || !in.read(reinterpret_cast<char*>(tail), 12)) return true;
    return std::memcmp(tail, kEnd, sizeof kEnd) != 0;
}

// The one file STEM.<image extension> there is: "" or why not (none, or several to choose from).
std::string findImage(const std::string& stem, std::string& path) {
    std::vector<std::string> found;
    std::error_code ec;
    for (const char* e : kImageExtensions)
        if (fs::is_regular_file(stem + e, ec)) found.push_back(stem + e);
    if (found.size() == 1) {
        path = found[0];
        return {};
    }
    path = stem + ".png";
    if (found.empty())
        return path + ": missing (nor is there a " + stem + ".jpg, .jpeg, .tif, .tiff, .bmp or .pgm)";
    return found[0] + " and " + found[1] + ": two images for one shot; keep one of them";
}

// Splits one CSV line into fields (no quoting: our files hold numbers only).
std::vector<std::string> splitCsv(const std::string& line) {
    std::vector<std::string> out;
    std::string field;
    std::istringstream ss(line);
    while (std::getline(ss, field, ',')) out.push_back(field);
    if (!line.empty() && line.back() == ',') out.emplace_back();
    return out;
}

bool parseInt64(const std::string& s, std::int64_t& v) {
    if (s.empty()) return false;
    char* end = nullptr;
    errno = 0;
    const long long x = std::strtoll(s.c_str(), &end, 10);
    if (errno != 0 || *end != '\0') return false;
    v = x;
    return true;
}

bool parseDouble(const std::string& s, double& v) {
    if (s.empty()) return false;
    char* end = nullptr;
    errno = 0;
    const double x = std::strtod(s.c_str(), &end);
    if (errno != 0 || *end != '\0') return false;
    v = x;
    return true;
}

// Reads a CSV with an exact header; calls row(fields, lineNo) for each data line, which returns
// an error text or "". Blank lines and a trailing '\r' are tolerated.
template <typename RowFn>
std::string readCsv(const std::string& path, const char* header, size_t columns, RowFn row) {
    std::ifstream in(path);
    if (!in) return path + ": cannot open: " + std::strerror(errno);
    std::string line;
    int lineNo = 0;
    bool sawHeader = false;
    while (std::getline(in, line)) {
        ++lineNo;
        if (!line.empty() && line.back() == '\r') line.pop_back();
        if (line.empty()) continue;
        if (!sawHeader) {
            if (line != header) {
                return path + ":" + std::to_string(lineNo) + ": header must be '" + header + "', found '" +
                       line + "'";
            }
            sawHeader = true;
            continue;
        }
        const std::vector<std::string> f = splitCsv(line);
        if (f.size() != columns) {
            return path + ":" + std::to_string(lineNo) + ": expected " + std::to_string(columns) +
                   " fields, found " + std::to_string(f.size());
        }
        const std::string err = row(f, lineNo);
        if (!err.empty()) return path + ":" + std::to_string(lineNo) + ": " + err;
    }
    if (!sawHeader) return path + ": empty file (expected header '" + std::string(header) + "')";
    return {};
}

}  // namespace

// ---------------------------------------------------------------- CSV files

std::vector<measure::StampRef> pairingRefs(const std::vector<FrameStamp>& stamps) {
    std::vector<measure::StampRef> out;
    out.reserve(stamps.size());
    for (size_t i = 0; i < stamps.size(); ++i)
        out.push_back({stamps[i].monoNs, stamps[i].index, static_cast<std::int64_t>(i)});
    return out;
}

std::string writeTimestampsCsv(const std::string& path, const std::vector<FrameStamp>& stamps) {
    std::string s = std::string(kTimestampsHeader) + "\n";
    char buf[64];
    for (const FrameStamp& st : stamps) {
        std::snprintf(buf, sizeof buf, "%lld,%lld\n", static_cast<long long>(st.index),
                      static_cast<long long>(st.monoNs));
        s += buf;
    }
    return writeFileAtomically(path, s);
}

std::string readTimestampsCsv(const std::string& path, std::vector<FrameStamp>& stamps) {
    std::vector<FrameStamp> out;
    const std::string err = readCsv(path, kTimestampsHeader, 2, [&](const std::vector<std::string>& f, int) {
        FrameStamp st;
        if (!parseInt64(f[0], st.index) || st.index < 0)
            return std::string("index '") + f[0] + "' is not a non-negative integer";
        if (!parseInt64(f[1], st.monoNs)) return std::string("timestamp_ns '") + f[1] + "' is not an integer";
        if (!out.empty() && st.index <= out.back().index)
            return std::string("index ") + f[0] + " does not increase";
        if (!out.empty() && st.monoNs <= out.back().monoNs)
            return std::string("timestamp_ns ") + f[1] + " does not increase";
        out.push_back(st);
        return std::string();
    });
    if (!err.empty()) return err;
    stamps = std::move(out);
    return {};
}

std::string writeTruthCsv(const std::string& path, const std::vector<TruthRow>& rows) {
    std::string s = std::string(kTruthHeader) + "\n";
    char buf[256];
    for (const TruthRow& r : rows) {
        std::snprintf(buf, sizeof buf, "%lld,%lld,%.6f,%.6f,%.6f,%.6f,%d\n", static_cast<long long>(r.index),
                      static_cast<long long>(r.monoNs), r.diameterMm, r.axisXMm, r.axisYMm, r.axisZMm,
                      r.present ? 1 : 0);
        s += buf;
    }
    return writeFileAtomically(path, s);
}

std::string readTruthCsv(const std::string& path, std::vector<TruthRow>& rows) {
    std::vector<TruthRow> out;
    const std::string err = readCsv(path, kTruthHeader, 7, [&](const std::vector<std::string>& f, int) {
        TruthRow r;
        std::int64_t present = 0;
        if (!parseInt64(f[0], r.index)) return std::string("index '") + f[0] + "' is not an integer";
        if (!parseInt64(f[1], r.monoNs)) return std::string("timestamp_ns '") + f[1] + "' is not an integer";
        if (!parseDouble(f[2], r.diameterMm) || !parseDouble(f[3], r.axisXMm) ||
            !parseDouble(f[4], r.axisYMm) || !parseDouble(f[5], r.axisZMm))
            return std::string("diameter/axis fields must be numbers");
        if (!parseInt64(f[6], present) || (present != 0 && present != 1))
            return std::string("present must be 0 or 1");
        r.present = present == 1;
        out.push_back(r);
        return std::string();
    });
    if (!err.empty()) return err;
    rows = std::move(out);
    return {};
}

// ---------------------------------------------------------------- images and folders

std::string frameStem(std::int64_t index) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%06lld", static_cast<long long>(index));
    return buf;
}

std::string frameFileName(std::int64_t index) { return frameStem(index) + ".png"; }

std::string shotsIntrinsicsDir(const std::string& shotsDir, Side side) {
    return shotsDir + "/intrinsics/" + sideName(side);
}

std::string shotsBoardPath(const std::string& shotsDir, bool high, Side side) {
    return shotsDir + "/boards/" + (high ? "high/" : "low/") + sideName(side) + ".png";
}

std::string findShotsBoard(const std::string& shotsDir, bool high, Side side, std::string& path) {
    return findImage(shotsDir + "/boards/" + (high ? "high/" : "low/") + sideName(side), path);
}

std::vector<std::string> listImages(const std::string& dir) {
    std::vector<std::string> out;
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) return out;
    for (const auto& e : fs::directory_iterator(dir, ec)) {
        if (e.is_regular_file(ec) && hasImageExtension(e.path())) out.push_back(e.path().string());
    }
    std::sort(out.begin(), out.end());
    return out;
}

std::string writeImage(const std::string& path, const cv::Mat& image) {
    if (image.empty()) return path + ": refusing to write an empty image";
    if (image.depth() != CV_8U && image.depth() != CV_16U)
        return path + ": only 8- and 16-bit images are written";
    std::error_code ec;
    const fs::path parent = fs::path(path).parent_path();
    if (!parent.empty()) fs::create_directories(parent, ec);
    if (ec) return "cannot create folder " + parent.string() + ": " + ec.message();
    try {
        // Fastest PNG compression: recordings are large and rewritten often; size matters less.
        if (!cv::imwrite(path, image, {cv::IMWRITE_PNG_COMPRESSION, 1})) return path + ": cannot write image";
    } catch (const cv::Exception& e) {
        return path + ": cannot write image: " + e.what();
    }
    return {};
}

std::string readImage(const std::string& path, cv::Mat& image) {
    std::error_code ec;
    if (!fs::exists(path, ec)) return path + ": no such file";
    if (!fs::is_regular_file(path, ec)) return path + ": not a regular file";
    // A PNG cut short (copied while written, a disk that filled up) is told by its missing end
    // chunk before libpng sees it: libpng would print a bare "Read Error" to stderr, naming nothing.
    if (isTruncatedPng(path))
        return path +
               ": cannot decode image: a truncated PNG (its end chunk is missing: cut short while "
               "being written or copied?)";
    try {
        image = cv::imread(path, cv::IMREAD_UNCHANGED);
    } catch (const cv::Exception& e) {
        return path + ": cannot decode image: " + e.what();
    }
    if (image.empty())
        return path + ": cannot decode image (corrupt, truncated or not an image format OpenCV reads)";
    if (image.depth() != CV_8U && image.depth() != CV_16U)
        return path + ": only 8- and 16-bit images are supported";
    if (image.channels() == 4) cv::cvtColor(image, image, cv::COLOR_BGRA2BGR);
    return {};
}

// ---------------------------------------------------------------- writer

std::string RecordingWriter::open(const std::string& dir) {
    std::error_code ec;
    for (Side s : {Side::Left, Side::Right}) {
        fs::create_directories(fs::path(dir) / sideName(s), ec);
        if (ec) return "cannot create recording folder " + dir + ": " + ec.message();
    }
    dir_ = dir;
    stamps_[0].clear();
    stamps_[1].clear();
    return {};
}

std::string RecordingWriter::writeFrame(Side side, const FrameStamp& stamp, const cv::Mat& image) {
    auto& st = stamps_[sideIndex(side)];
    if (dir_.empty()) return "recording writer: open() was not called";
    if (!st.empty() && (stamp.index <= st.back().index || stamp.monoNs <= st.back().monoNs))
        return std::string("recording writer: ") + sideName(side) + " frame " + std::to_string(stamp.index) +
               " does not follow frame " + std::to_string(st.back().index);
    const std::string err = writeImage(dir_ + "/" + sideName(side) + "/" + frameFileName(stamp.index), image);
    if (!err.empty()) return err;
    st.push_back(stamp);
    return {};
}

std::string RecordingWriter::finish(const std::vector<TruthRow>& truth) {
    for (Side s : {Side::Left, Side::Right}) {
        const std::string err = writeTimestampsCsv(timestampsPath(dir_, s), stamps_[sideIndex(s)]);
        if (!err.empty()) return err;
    }
    if (!truth.empty()) return writeTruthCsv(dir_ + "/truth.csv", truth);
    return {};
}

// ---------------------------------------------------------------- reader

struct RecordingReader::Video {
    std::string path;
    cv::VideoCapture cap;
    size_t next = 0;  // position the capture will deliver next
};

RecordingReader::RecordingReader() = default;
RecordingReader::~RecordingReader() = default;

namespace {

std::string findVideo(const std::string& dir, Side side) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) return {};
    for (const auto& e : fs::directory_iterator(dir, ec)) {
        if (!e.is_regular_file(ec)) continue;
        if (e.path().stem().string() == sideName(side) && !hasImageExtension(e.path()) &&
            e.path().extension() != ".csv")
            return e.path().string();
    }
    return {};
}

}  // namespace

std::string RecordingReader::open(const std::string& dir, double fallbackFps) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) return dir + ": recording folder not found";
    dir_ = dir;
    truth_.clear();
    for (Side s : {Side::Left, Side::Right}) {
        const int k = sideIndex(s);
        stamps_[k].clear();
        video_[k].reset();
        const std::string frames = dir + "/" + sideName(s);
        const std::string csv = timestampsPath(dir, s);
        const bool haveCsv = fs::exists(csv, ec);
        if (fs::is_directory(frames, ec)) {
            if (!haveCsv)
                return csv + ": missing (a PNG-sequence recording needs the timestamps of every frame)";
            std::string err = readTimestampsCsv(csv, stamps_[k]);
            if (!err.empty()) return err;
            // One image format per camera, the first frame's.
            frameExt_[k] = ".png";
            if (!stamps_[k].empty()) {
                std::string first;
                const std::string stem = frames + "/" + frameStem(stamps_[k][0].index);
                if (std::string e = findImage(stem, first); !e.empty()) return e + " (listed in " + csv + ")";
                frameExt_[k] = first.substr(stem.size());
            }
            for (const FrameStamp& st : stamps_[k]) {
                const std::string p = frames + "/" + frameStem(st.index) + frameExt_[k];
                if (!fs::exists(p, ec))
                    return p + ": listed in " + csv + " but missing (the " + sideName(s) +
                           " camera's frames are " + frameExt_[k] + " files, as its first one)";
            }
            continue;
        }
        const std::string video = findVideo(dir, s);
        if (video.empty())
            return dir + ": no " + sideName(s) + "/ frame folder and no " + sideName(s) + ".<video> file";
        auto v = std::make_unique<Video>();
        v->path = video;
        try {
            v->cap.open(video);
        } catch (const cv::Exception& e) {
            return video + ": cannot open video: " + e.what();
        }
        if (!v->cap.isOpened()) return video + ": cannot open video (no OpenCV backend reads it)";
        if (haveCsv) {
            std::string err = readTimestampsCsv(csv, stamps_[k]);
            if (!err.empty()) return err;
        } else {
            if (!(fallbackFps > 0.0))
                return csv + ": missing, and no frame rate was given to time the video " + video;
            const double n = v->cap.get(cv::CAP_PROP_FRAME_COUNT);
            if (!(n > 0)) return video + ": frame count unknown; give a timestamps CSV";
            for (std::int64_t i = 0; i < static_cast<std::int64_t>(n); ++i)
                stamps_[k].push_back(
                    {i, static_cast<std::int64_t>(std::llround(1e9 * static_cast<double>(i) / fallbackFps))});
        }
        video_[k] = std::move(v);
    }
    const std::string truthPath = dir + "/truth.csv";
    if (fs::exists(truthPath, ec)) {
        std::string err = readTruthCsv(truthPath, truth_);
        if (!err.empty()) return err;
    }
    return {};
}

const std::vector<FrameStamp>& RecordingReader::stamps(Side side) const { return stamps_[sideIndex(side)]; }

std::string RecordingReader::framePath(Side side, size_t i) const {
    const int k = sideIndex(side);
    if (i >= stamps_[k].size()) return {};
    if (video_[k]) return video_[k]->path + " frame " + std::to_string(i);
    return dir_ + "/" + sideName(side) + "/" + frameStem(stamps_[k][i].index) + frameExt_[k];
}

std::string RecordingReader::readFrame(Side side, size_t i, cv::Mat& image) {
    const int k = sideIndex(side);
    if (i >= stamps_[k].size())
        return std::string(sideName(side)) + " frame position " + std::to_string(i) + " is past the end (" +
               std::to_string(stamps_[k].size()) + " frames)";
    if (!video_[k]) return readImage(framePath(side, i), image);
    Video& v = *video_[k];
    // Videos index frames by position in the file; the CSV's index column names them.
    if (v.next != i) {
        v.cap.set(cv::CAP_PROP_POS_FRAMES, static_cast<double>(i));
        v.next = i;
    }
    try {
        if (!v.cap.read(image) || image.empty()) return v.path + ": cannot decode frame " + std::to_string(i);
    } catch (const cv::Exception& e) {
        return v.path + ": cannot decode frame " + std::to_string(i) + ": " + e.what();
    }
    ++v.next;
    return {};
}

}  // namespace hotgauge::io
