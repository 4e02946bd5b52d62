// The appended CSV (io/csv_appender.h) against a real file: a restart appends, another header is
// refused, a full disk loses whole rows only (counted, logged once each way), rotation keeps the
// newest rows; and the measurement CSV's header only ever gains columns at its end.
#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>
#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>

#include "io/csv_appender.h"
#include "io/log.h"
#include "io/measurement_csv.h"
#include "tests/support/tool_run.h"

namespace hotgauge::io {
namespace {

namespace fs = std::filesystem;
using testsupport::readText;

const std::string kHeader = "a,b,c\n";

class CsvAppenderTest : public ::testing::Test {
  protected:
    void SetUp() override {
        dir_ = testsupport::freshTempDir("csv_" + testsupport::currentTestName());
        path_ = dir_ + "/live.csv";
        // The output module's log lines, read by the cases (its own sink stays: the log still goes out).
        sink_ = std::make_shared<spdlog::sinks::ostream_sink_mt>(log_);
        moduleLogger("output")->sinks().push_back(sink_);
    }
    void TearDown() override {
        auto& sinks = moduleLogger("output")->sinks();
        sinks.erase(std::remove(sinks.begin(), sinks.end(), sink_), sinks.end());
        fs::remove_all(dir_);
    }
    static std::string row(int i) { return std::to_string(i) + ",x,y\n"; }
    static int countOf(const std::string& text, const std::string& what) {
        int n = 0;
        for (size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
        return n;
    }
    std::string dir_, path_;
    std::ostringstream log_;
    std::shared_ptr<spdlog::sinks::ostream_sink_mt> sink_;
};

TEST_F(CsvAppenderTest, ARestartAppendsAndTheHeaderIsWrittenOnce) {
    {
        CsvAppender f;
        ASSERT_EQ(f.open(path_, kHeader), "");
        EXPECT_TRUE(f.append(row(1)));
        EXPECT_TRUE(f.append(row(2)));
    }
    CsvAppender again;
    ASSERT_EQ(again.open(path_, kHeader), "");
    EXPECT_TRUE(again.append(row(3)));
    EXPECT_EQ(readText(path_), kHeader + row(1) + row(2) + row(3));
    EXPECT_EQ(again.rowsNotWritten(), 0);
}

TEST_F(CsvAppenderTest, AnEmptyFileGetsTheHeader) {
    std::ofstream(path_).close();
    CsvAppender f;
    ASSERT_EQ(f.open(path_, kHeader), "");
    EXPECT_TRUE(f.append(row(1)));
    EXPECT_EQ(readText(path_), kHeader + row(1));
}

TEST_F(CsvAppenderTest, AFileWithAnotherHeaderIsRefusedAndLeftAlone) {
    std::ofstream(path_) << "time,value\n1,2\n";
    CsvAppender f;
    const std::string err = f.open(path_, kHeader);
    EXPECT_NE(err.find(path_), std::string::npos) << err;
    EXPECT_NE(err.find("'time,value'"), std::string::npos) << err;
    EXPECT_NE(err.find("move it away"), std::string::npos) << err;
    EXPECT_EQ(readText(path_), "time,value\n1,2\n");
}

// Our own file of an earlier version (its header lacks the newest columns): set aside as a
// rotation would, a new file begun, nothing lost and no formats mixed.
TEST_F(CsvAppenderTest, AFileOfAnEarlierVersionIsSetAsideAndANewOneBegun) {
    std::ofstream(path_ + ".1") << kHeader << row(0);  // an older rotated file moves on
    std::ofstream(path_) << "a,b\n1,2\n";
    CsvAppender f;
    ASSERT_EQ(f.open(path_, kHeader), "");
    EXPECT_TRUE(f.append(row(1)));
    EXPECT_EQ(readText(path_), kHeader + row(1));
    EXPECT_EQ(readText(path_ + ".1"), "a,b\n1,2\n");
    EXPECT_EQ(readText(path_ + ".2"), kHeader + row(0));
    EXPECT_EQ(countOf(log_.str(), "written by an earlier version (its header lacks the columns c)"), 1)
        << log_.str();
}

TEST_F(CsvAppenderTest, AnIncompleteLastRowOfAnEarlierRunIsCutOff) {
    std::ofstream(path_) << kHeader << row(1) << "2,x";
    CsvAppender f;
    ASSERT_EQ(f.open(path_, kHeader), "");
    EXPECT_TRUE(f.append(row(3)));
    EXPECT_EQ(readText(path_), kHeader + row(1) + row(3));
    EXPECT_EQ(countOf(log_.str(), "cut off an incomplete last row (3 bytes)"), 1) << log_.str();
}

// A file size limit (RLIMIT_FSIZE: EFBIG, the same short write then failure as a disk filling up)
// that stops the file in the middle of a row, then is lifted, as space returns.
TEST_F(CsvAppenderTest, AFullDiskLosesWholeRowsOnlyCountedAndLoggedOnceEachWay) {
    CsvAppender f;
    ASSERT_EQ(f.open(path_, kHeader), "");
    ASSERT_TRUE(f.append(row(1)));
    ASSERT_TRUE(f.append(row(2)));
    rlimit old{};
    ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &old), 0);
    const auto previous = std::signal(SIGXFSZ, SIG_IGN);
    const rlimit small{static_cast<rlim_t>(fs::file_size(path_) + 3), old.rlim_max};
    ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
    const bool third = f.append(row(3));  // 3 bytes of it fit
    const bool fourth = f.append(row(4));
    const bool fifth = f.append(row(5));
    const bool writingWhileFull = f.writing();
    ::setrlimit(RLIMIT_FSIZE, &old);
    std::signal(SIGXFSZ, previous);
    EXPECT_FALSE(third);
    EXPECT_FALSE(fourth);
    EXPECT_FALSE(fifth);
    EXPECT_FALSE(writingWhileFull);
    EXPECT_EQ(f.rowsNotWritten(), 3);
    EXPECT_TRUE(f.append(row(6)));
    EXPECT_TRUE(f.writing());
    EXPECT_EQ(readText(path_), kHeader + row(1) + row(2) + row(6));  // no part of row 3
    EXPECT_EQ(countOf(log_.str(), "could not write rows"), 1) << log_.str();
    EXPECT_EQ(countOf(log_.str(), "could not write rows: File too large (file size limit reached)"), 1)
        << log_.str();
    EXPECT_EQ(countOf(log_.str(),
                      "writing again; could not write 3 rows while it failed (file size limit reached)"),
              1)
        << log_.str();
}

// /dev/full: every write fails with ENOSPC. Counted, said once, no error at open.
TEST_F(CsvAppenderTest, ADeviceThatIsFullCountsEveryRowAndSaysSoOnce) {
    CsvAppender f;
    ASSERT_EQ(f.open("/dev/full", kHeader), "");
    for (int i = 0; i < 5; ++i) EXPECT_FALSE(f.append(row(i)));
    EXPECT_EQ(f.rowsNotWritten(), 5);
    EXPECT_FALSE(f.writing());
    EXPECT_EQ(countOf(log_.str(), "could not write rows"), 1) << log_.str();
    EXPECT_EQ(countOf(log_.str(), "(disk full)"), 1) << log_.str();
}

TEST_F(CsvAppenderTest, RotationKeepsTheNewestFilesEachWithTheHeader) {
    CsvAppenderOptions o;
    o.maxBytes = static_cast<std::int64_t>(kHeader.size() + 3 * row(10).size());  // three rows a file
    o.keepCount = 2;
    CsvAppender f;
    ASSERT_EQ(f.open(path_, kHeader, o), "");
    for (int i = 10; i < 20; ++i) ASSERT_TRUE(f.append(row(i)));
    EXPECT_EQ(readText(path_), kHeader + row(19));
    EXPECT_EQ(readText(path_ + ".1"), kHeader + row(16) + row(17) + row(18));
    EXPECT_EQ(readText(path_ + ".2"), kHeader + row(13) + row(14) + row(15));
    EXPECT_FALSE(fs::exists(path_ + ".3"));
    EXPECT_EQ(f.rowsNotWritten(), 0);
}

TEST(MeasurementCsv, TheHeaderOnlyGainsColumnsAtItsEnd) {
    // Every header this program wrote before: a reader that knows one finds its columns in place.
    const std::string before =
        "timestamp_ns,left_index,right_index,diameter_mm,diameter_planar_mm,height_mm,qr,profiles,"
        "spread_mm,valid";
    EXPECT_EQ(measurementCsvHeader().rfind(before + ",", 0), 0u) << measurementCsvHeader();
    EXPECT_EQ(measurementCsvHeader().rfind(before + ",time_utc,", 0), 0u) << measurementCsvHeader();
    EXPECT_EQ(measurementCsvHeader(), before + ",time_utc,diameter_sigma_mm,height_sigma_mm\n");
}

// The daemon's file of the version before the uncertainties (its header ended at time_utc): an
// upgraded daemon sets it aside and begins a new file; the same header with a column renamed is
// another format, refused.
TEST_F(CsvAppenderTest, TheMeasurementCsvOfThePreviousVersionIsSetAsideAnotherIsRefused) {
    const std::string& ours = measurementCsvHeader();
    const std::string previous = ours.substr(0, ours.find(",diameter_sigma_mm")) + "\n";
    const std::string oldRow = "5,1,2,190.0100,nan,250.000,nan,40,0.0100,1,\n";
    std::ofstream(path_) << previous << oldRow;
    CsvAppender f;
    ASSERT_EQ(f.open(path_, ours), "");
    const std::string newRow = measurementCsvRow(6, 2, 3, measure::Measurement{});
    EXPECT_TRUE(f.append(newRow));
    EXPECT_EQ(readText(path_), ours + newRow);
    EXPECT_EQ(readText(path_ + ".1"), previous + oldRow);
    EXPECT_EQ(countOf(log_.str(),
                      "written by an earlier version (its header lacks the columns "
                      "diameter_sigma_mm,height_sigma_mm): moved to " +
                          path_ + ".1"),
              1)
        << log_.str();

    const std::string renamed = dir_ + "/renamed.csv";
    std::string other = ours;
    other.replace(other.find("height_sigma_mm"), 15, "height_sd_mm");
    std::ofstream(renamed) << other << "1\n";
    CsvAppender g;
    const std::string err = g.open(renamed, ours);
    EXPECT_NE(err.find("its first line is not the header"), std::string::npos) << err;
    EXPECT_EQ(readText(renamed), other + "1\n");
    EXPECT_FALSE(fs::exists(renamed + ".1"));
}

TEST(MeasurementCsv, TimeUtcIsIso8601WithMillisecondsOrEmpty) {
    EXPECT_EQ(utcIsoMs(1'700'000'000'123'456'789LL), "2023-11-14T22:13:20.123Z");
    EXPECT_EQ(utcIsoMs(0), "");
    measure::Measurement m;
    const std::string offline = measurementCsvRow(5, 1, 2, m);
    EXPECT_EQ(offline.substr(offline.size() - 12), ",0,,nan,nan\n") << offline;  // valid 0, time_utc empty
    const std::string live = measurementCsvRow(5, 1, 2, m, 1'700'000'000'123'456'789LL);
    EXPECT_EQ(live.substr(live.size() - 36), ",0,2023-11-14T22:13:20.123Z,nan,nan\n") << live;
}

// The uncertainties as the other mm columns (four decimals); nan when the pair is not valid, as
// its diameter is, even when the engine gave them a number (a pair refused for its sigma).
TEST(MeasurementCsv, TheSigmasAreWrittenForAValidPairOnly) {
    measure::Measurement m;
    m.valid = true;
    m.diameterMm = 190.01234;
    m.diameterSigmaMm = 0.031249;
    m.heightSigmaMm = 0.42;
    EXPECT_EQ(measurementCsvRow(5, 1, 2, m), "5,1,2,190.0123,0.0000,0.000,0.00,0,0.0000,1,,0.0312,0.4200\n");
    m.heightSigmaMm = std::nan("");
    const std::string noHeight = measurementCsvRow(5, 1, 2, m);
    EXPECT_EQ(noHeight.substr(noHeight.size() - 12), ",0.0312,nan\n") << noHeight;
    m.valid = false;
    m.invalidReason = "diameter sigma 0.31 mm > measurement.max_diameter_sigma_mm";
    const std::string refused = measurementCsvRow(5, 1, 2, m);
    EXPECT_EQ(refused.substr(refused.size() - 12), ",0,,nan,nan\n") << refused;
}

}  // namespace
}  // namespace hotgauge::io
