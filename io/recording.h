// The recording and calibration-shot folder formats (docs/formats.md): writing and reading.
#pragma once

#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/measure/pairing.h"
#include "core/side.h"

namespace hotgauge::io {

using hotgauge::Side;

// One captured frame's identity: index (the camera's sequence number; gaps are drops) and
// the capture time on the host's monotonic clock.
struct FrameStamp {
    std::int64_t index = 0;
    std::int64_t monoNs = 0;
};

// A recording's stamps as the pairing takes them (core/measure/pairing.h): position i is stamp i.
[[nodiscard]] std::vector<measure::StampRef> pairingRefs(const std::vector<FrameStamp>& stamps);

// Ground truth of one left frame (truth.csv).
struct TruthRow {
    std::int64_t index = 0;
    std::int64_t monoNs = 0;
    double diameterMm = 0.0;
    double axisXMm = 0.0, axisYMm = 0.0, axisZMm = 0.0;  // a point on the bar axis (see formats.md)
    bool present = false;
};

// ---- Recording folder: left/NNNNNN.png, right/NNNNNN.png (or another image format, one per
// camera), {left,right}_timestamps.csv, truth.csv
class RecordingWriter {
  public:
    // Creates dir (and dir/left, dir/right). Returns an error message or "".
    [[nodiscard]] std::string open(const std::string& dir);
    // 8- or 16-bit, 1 or 3 channels. Frames of one camera must come in increasing index.
    [[nodiscard]] std::string writeFrame(Side side, const FrameStamp& stamp, const cv::Mat& image);
    // Writes the timestamp CSVs and, when rows are given, truth.csv (each atomically).
    [[nodiscard]] std::string finish(const std::vector<TruthRow>& truth);

  private:
    std::string dir_;
    std::vector<FrameStamp> stamps_[2];
};

// Reads either layout of a recording: image sequences (NNNNNN.png, or another format of
// listImages, one per camera), or one video file per camera
// (dir/left.<ext>, dir/right.<ext>, whatever OpenCV videoio opens) with the timestamp CSVs or,
// when those are absent, a frame rate.
class RecordingReader {
  public:
    RecordingReader();
    ~RecordingReader();
    RecordingReader(const RecordingReader&) = delete;
    RecordingReader& operator=(const RecordingReader&) = delete;

    // fallbackFps is used only for videos without a timestamps CSV (0 = refuse such videos).
    [[nodiscard]] std::string open(const std::string& dir, double fallbackFps = 0.0);
    [[nodiscard]] const std::vector<FrameStamp>& stamps(Side side) const;
    // Where frame number `i` is read from, for messages: its file, or "VIDEO frame N".
    [[nodiscard]] std::string framePath(Side side, size_t i) const;
    // Reads frame number `i` (position in stamps(side), not its index) as stored (8/16-bit,
    // grey or colour). Returns an error message naming the file, or "".
    [[nodiscard]] std::string readFrame(Side side, size_t i, cv::Mat& image);
    // truth.csv when present (hasTruth() false otherwise).
    [[nodiscard]] bool hasTruth() const { return !truth_.empty(); }
    [[nodiscard]] const std::vector<TruthRow>& truth() const { return truth_; }
    [[nodiscard]] const std::string& dir() const { return dir_; }

  private:
    struct Video;
    std::string dir_;
    std::vector<FrameStamp> stamps_[2];
    std::vector<TruthRow> truth_;
    std::unique_ptr<Video> video_[2];  // null for image sequences
    std::string frameExt_[2];          // image sequences: the camera's file extension (".png", ...)
};

// ---- CSV files used by both layouts.
[[nodiscard]] std::string writeTimestampsCsv(const std::string& path, const std::vector<FrameStamp>& stamps);
[[nodiscard]] std::string readTimestampsCsv(const std::string& path, std::vector<FrameStamp>& stamps);
[[nodiscard]] std::string writeTruthCsv(const std::string& path, const std::vector<TruthRow>& rows);
[[nodiscard]] std::string readTruthCsv(const std::string& path, std::vector<TruthRow>& rows);

// ---- Calibration shots folder:
//   intrinsics/left/*.png, intrinsics/right/*.png   (optional when the config gives intrinsics)
//   boards/low/left.png, boards/low/right.png, boards/high/left.png, boards/high/right.png
[[nodiscard]] std::string frameStem(std::int64_t index);      // "000042"
[[nodiscard]] std::string frameFileName(std::int64_t index);  // "000042.png", as frames are written
[[nodiscard]] std::string shotsIntrinsicsDir(const std::string& shotsDir, Side side);
// The board shot as written (boards/low/left.png, ...).
[[nodiscard]] std::string shotsBoardPath(const std::string& shotsDir, bool high, Side side);
// The board shot as found: boards/low/left.<ext> in any format listImages takes. "" or why not
// (missing, naming the .png path; or two of them).
[[nodiscard]] std::string findShotsBoard(const std::string& shotsDir, bool high, Side side,
                                         std::string& path);
// Sorted list of the image files (png, jpg, jpeg, tif, tiff, bmp, pgm) in a folder; empty when
// the folder is absent.
[[nodiscard]] std::vector<std::string> listImages(const std::string& dir);
// Writes an image, creating parent folders. Returns an error or "".
[[nodiscard]] std::string writeImage(const std::string& path, const cv::Mat& image);
// Reads an image unchanged (keeps 16-bit). Error names the file and says why.
[[nodiscard]] std::string readImage(const std::string& path, cv::Mat& image);

}  // namespace hotgauge::io
