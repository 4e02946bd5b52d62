// Recording folder format: write/read round trip, CSV validation, missing and corrupt frames.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "io/atomic_file.h"
#include "io/recording.h"
#include "tests/support/files.h"

namespace hotgauge::io {
namespace {

namespace fs = std::filesystem;

using testsupport::writeText;

cv::Mat pattern(int seed, int depth) {
    cv::Mat m(48, 64, depth);
    cv::randu(m, 0, depth == CV_16U ? 65535 : 255);
    m.at<unsigned char>(0, 0) = static_cast<unsigned char>(seed);
    return m;
}

TEST(Recording, RoundTripPngSequenceWithTruth) {
    const fs::path d = testsupport::freshTempDir("recording_roundtrip");
    RecordingWriter w;
    ASSERT_EQ(w.open(d.string()), "");
    std::vector<cv::Mat> left, right;
    for (int i = 0; i < 4; ++i) {
        if (i == 2) continue;  // a dropped left frame
        left.push_back(pattern(i, CV_8U));
        ASSERT_EQ(w.writeFrame(Side::Left, {i, 1'000'000'000LL + i * 33'333'333LL}, left.back()), "");
    }
    for (int i = 0; i < 4; ++i) {
        right.push_back(pattern(10 + i, CV_16U));
        ASSERT_EQ(w.writeFrame(Side::Right, {i, 1'004'000'000LL + i * 33'333'000LL}, right.back()), "");
    }
    std::vector<TruthRow> truth{{0, 1'000'000'000LL, 190.25, 0.5, -1.0, 250.125, true},
                                {1, 1'033'333'333LL, 0.0, 0.0, 0.0, 0.0, false}};
    ASSERT_EQ(w.finish(truth), "");

    RecordingReader r;
    ASSERT_EQ(r.open(d.string()), "");
    ASSERT_EQ(r.stamps(Side::Left).size(), 3u);
    ASSERT_EQ(r.stamps(Side::Right).size(), 4u);
    EXPECT_EQ(r.stamps(Side::Left)[2].index, 3);
    EXPECT_EQ(r.stamps(Side::Right)[3].monoNs, 1'004'000'000LL + 3 * 33'333'000LL);
    for (size_t i = 0; i < left.size(); ++i) {
        cv::Mat img;
        ASSERT_EQ(r.readFrame(Side::Left, i, img), "");
        EXPECT_EQ(cv::norm(img, left[i], cv::NORM_INF), 0.0);
    }
    cv::Mat img16;
    ASSERT_EQ(r.readFrame(Side::Right, 3, img16), "");
    EXPECT_EQ(img16.depth(), CV_16U);
    EXPECT_EQ(cv::norm(img16, right[3], cv::NORM_INF), 0.0);
    ASSERT_TRUE(r.hasTruth());
    ASSERT_EQ(r.truth().size(), 2u);
    EXPECT_DOUBLE_EQ(r.truth()[0].diameterMm, 190.25);
    EXPECT_DOUBLE_EQ(r.truth()[0].axisZMm, 250.125);
    EXPECT_TRUE(r.truth()[0].present);
    EXPECT_FALSE(r.truth()[1].present);
    cv::Mat none;
    EXPECT_NE(r.readFrame(Side::Left, 3, none).find("past the end"), std::string::npos);
}

TEST(Recording, BadTimestampFilesGetLineNumberedErrors) {
    struct Case {
        const char* csv;
        const char* expect;
    };
    const Case cases[] = {
        {"", "empty file"},
        {"idx,ts\n0,1\n", "header must be 'index,timestamp_ns'"},
        {"index,timestamp_ns\n0,100\n1\n", ":3: expected 2 fields"},
        {"index,timestamp_ns\n0,100\nx,200\n", ":3: index 'x'"},
        {"index,timestamp_ns\n0,100\n1,1e9\n", ":3: timestamp_ns '1e9'"},
        {"index,timestamp_ns\n0,100\n0,200\n", ":3: index 0 does not increase"},
        {"index,timestamp_ns\n0,100\n1,100\n", ":3: timestamp_ns 100 does not increase"},
        {"index,timestamp_ns\n-1,100\n", ":2: index '-1'"},
    };
    const fs::path d = testsupport::freshTempDir("recording_badcsv");
    for (const Case& c : cases) {
        writeText(d / "t.csv", c.csv);
        std::vector<FrameStamp> st{{7, 7}};
        const std::string err = readTimestampsCsv((d / "t.csv").string(), st);
        EXPECT_NE(err.find(c.expect), std::string::npos) << "csv: " << c.csv << "\nerror: " << err;
        EXPECT_EQ(st.size(), 1u) << "a failed read must leave the output untouched";
    }
}

TEST(Recording, MissingAndCorruptFramesAreNamed) {
    const fs::path d = testsupport::freshTempDir("recording_corrupt");
    RecordingWriter w;
    ASSERT_EQ(w.open(d.string()), "");
    for (int i = 0; i < 2; ++i) {
        ASSERT_EQ(w.writeFrame(Side::Left, {i, 100 + i}, pattern(i, CV_8U)), "");
        ASSERT_EQ(w.writeFrame(Side::Right, {i, 105 + i}, pattern(i, CV_8U)), "");
    }
    ASSERT_EQ(w.finish({}), "");
    // Truncate one frame: the reader opens (the file exists) but the decode names it.
    const fs::path broken = d / "right" / "000001.png";
    fs::resize_file(broken, 20);
    RecordingReader r;
    ASSERT_EQ(r.open(d.string()), "");
    EXPECT_FALSE(r.hasTruth());
    cv::Mat img;
    const std::string err = r.readFrame(Side::Right, 1, img);
    EXPECT_NE(err.find("000001.png"), std::string::npos) << err;
    EXPECT_NE(err.find("cannot decode"), std::string::npos) << err;
    // Cut short further on (past the header, as a copy in progress leaves it): named as truncated,
    // and nothing of libpng's own ("libpng error: Read Error", naming no file) on stderr.
    const fs::path cut = d / "left" / "000001.png";
    fs::resize_file(cut, fs::file_size(cut) / 2);
    const std::string errPath = (d / "stderr.txt").string();
    std::fflush(stderr);
    const int saved = ::dup(2);
    const int to = ::open(errPath.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(to, 2);
    const std::string cutErr = r.readFrame(Side::Left, 1, img);
    std::fflush(stderr);
    ::dup2(saved, 2);
    ::close(saved);
    ::close(to);
    EXPECT_NE(cutErr.find(cut.string() + ": cannot decode image: a truncated PNG"), std::string::npos)
        << cutErr;
    EXPECT_EQ(testsupport::readText(errPath), "");
    // Remove a listed frame: open refuses and names it.
    fs::remove(d / "left" / "000000.png");
    RecordingReader r2;
    const std::string err2 = r2.open(d.string());
    EXPECT_NE(err2.find("left/000000.png"), std::string::npos) << err2;
    EXPECT_NE(err2.find("missing"), std::string::npos) << err2;
    // Missing timestamps.
    ASSERT_EQ(writeImage((d / "left" / "000000.png").string(), pattern(0, CV_8U)), "");
    fs::remove(d / "right_timestamps.csv");
    RecordingReader r3;
    EXPECT_NE(r3.open(d.string()).find("right_timestamps.csv"), std::string::npos);
    RecordingReader r4;
    EXPECT_NE(r4.open((d / "nope").string()).find("not found"), std::string::npos);
}

TEST(Recording, VideoFilesWithFallbackFrameRate) {
    const fs::path d = testsupport::freshTempDir("recording_video");
    for (const char* side : {"left", "right"}) {
        cv::VideoWriter vw((d / (std::string(side) + ".avi")).string(),
                           cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25.0, {64, 48}, true);
        if (!vw.isOpened()) GTEST_SKIP() << "this OpenCV build cannot write MJPEG AVI";
        for (int i = 0; i < 5; ++i) vw.write(cv::Mat(48, 64, CV_8UC3, cv::Scalar(40 * i, 40 * i, 40 * i)));
    }
    RecordingReader noFps;
    EXPECT_NE(noFps.open(d.string()).find("no frame rate"), std::string::npos);
    RecordingReader r;
    ASSERT_EQ(r.open(d.string(), 25.0), "");
    ASSERT_EQ(r.stamps(Side::Left).size(), 5u);
    EXPECT_EQ(r.stamps(Side::Left)[4].monoNs, 160'000'000);
    cv::Mat img;
    ASSERT_EQ(r.readFrame(Side::Right, 3, img), "");
    EXPECT_NEAR(cv::mean(img)[0], 120.0, 4.0);        // MJPEG is lossy; the frame is the fourth
    ASSERT_EQ(r.readFrame(Side::Right, 1, img), "");  // seeking back works
    EXPECT_NEAR(cv::mean(img)[0], 40.0, 4.0);
}

// The formats docs/formats.md lists are read in recordings too (one per camera, its first
// frame's): a TIFF camera beside a PNG one, lossless, and a frame in another format is named.
TEST(Recording, FramesInTheOtherListedFormatsAreRead) {
    const fs::path d = testsupport::freshTempDir("recording_formats");
    RecordingWriter w;
    ASSERT_EQ(w.open(d.string()), "");
    std::vector<cv::Mat> right;
    for (int i = 0; i < 3; ++i) {
        ASSERT_EQ(w.writeFrame(Side::Left, {i, 1000 + 100 * i}, pattern(i, CV_8U)), "");
        right.push_back(pattern(10 + i, CV_16U));
        ASSERT_EQ(w.writeFrame(Side::Right, {i, 1004 + 100 * i}, right.back()), "");
    }
    ASSERT_EQ(w.finish({}), "");
    for (int i = 0; i < 3; ++i) {
        const fs::path png = d / "right" / frameFileName(i);
        ASSERT_TRUE(
            cv::imwrite((d / "right" / (frameStem(i) + ".tif")).string(), right[static_cast<size_t>(i)]));
        fs::remove(png);
    }
    RecordingReader r;
    ASSERT_EQ(r.open(d.string()), "");
    EXPECT_EQ(r.framePath(Side::Right, 1), (d / "right" / "000001.tif").string());
    for (size_t i = 0; i < 3; ++i) {
        cv::Mat got;
        ASSERT_EQ(r.readFrame(Side::Right, i, got), "");
        EXPECT_EQ(cv::norm(got, right[i], cv::NORM_INF), 0.0) << "frame " << i;
    }
    // One camera, one format: a frame in another one is named as missing in the camera's.
    fs::rename(d / "right" / "000002.tif", d / "right" / "000002.png");
    const std::string err = r.open(d.string());
    EXPECT_NE(err.find((d / "right" / "000002.tif").string() + ": listed in"), std::string::npos) << err;
    EXPECT_NE(err.find("are .tif files"), std::string::npos) << err;
}

// Board shots in any listed format: found, and a missing one named with its .png path.
TEST(Shots, BoardShotsInTheListedFormatsAreFound) {
    const fs::path d = testsupport::freshTempDir("recording_shots");
    ASSERT_EQ(writeImage(shotsBoardPath(d.string(), false, Side::Left), pattern(1, CV_8U)), "");
    fs::create_directories(d / "boards" / "high");
    ASSERT_TRUE(cv::imwrite((d / "boards" / "high" / "right.JPG").string(), pattern(2, CV_8U)));
    std::string path;
    EXPECT_EQ(findShotsBoard(d.string(), false, Side::Left, path), "");
    EXPECT_EQ(path, shotsBoardPath(d.string(), false, Side::Left));
    EXPECT_EQ(findShotsBoard(d.string(), true, Side::Right, path), "");
    EXPECT_EQ(path, (d / "boards" / "high" / "right.JPG").string());
    const std::string missing = findShotsBoard(d.string(), true, Side::Left, path);
    EXPECT_NE(missing.find(shotsBoardPath(d.string(), true, Side::Left) + ": missing"), std::string::npos)
        << missing;
    EXPECT_NE(missing.find(".jpg, .jpeg, .tif"), std::string::npos) << missing;
    ASSERT_TRUE(cv::imwrite((d / "boards" / "high" / "right.bmp").string(), pattern(3, CV_8U)));
    const std::string two = findShotsBoard(d.string(), true, Side::Right, path);
    EXPECT_NE(two.find("two images for one shot"), std::string::npos) << two;
    // A folder's images (the intrinsics shots) match in any case.
    fs::create_directories(d / "views");
    ASSERT_TRUE(cv::imwrite((d / "views" / "a.Png").string(), pattern(4, CV_8U)));
    ASSERT_TRUE(cv::imwrite((d / "views" / "b.tif").string(), pattern(5, CV_8U)));
    std::ofstream(d / "views" / "notes.txt") << "not an image\n";
    EXPECT_EQ(listImages((d / "views").string()).size(), 2u);
}

TEST(AtomicFile, ReplacesWholeFileAndLeavesNoTemporary) {
    const fs::path d = testsupport::freshTempDir("recording_atomic");
    const std::string p = (d / "state.yaml").string();
    ASSERT_EQ(writeFileAtomically(p, "old\n"), "");
    ASSERT_EQ(writeFileAtomically(p, "new contents\n"), "");
    std::string s, err;
    ASSERT_TRUE(readWholeFile(p, s, err)) << err;
    EXPECT_EQ(s, "new contents\n");
    int files = 0;
    for ([[maybe_unused]] const auto& e : fs::directory_iterator(d)) ++files;
    EXPECT_EQ(files, 1);
    const std::string bad = writeFileAtomically((d / "no" / "such" / "dir.yaml").string(), "x");
    EXPECT_NE(bad.find("cannot create"), std::string::npos) << bad;
}

}  // namespace
}  // namespace hotgauge::io
