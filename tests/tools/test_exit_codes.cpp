// The one table of exit codes (common/exit_codes.h): printed by `hotgauge --help`, agreed by the
// systemd unit's RestartPreventExitStatus=, and used by the subcommands as it says.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <sstream>
#include <string>
#include <utility>

#include "common/exit_codes.h"
#include "tests/support/tool_run.h"

namespace hotgauge {
namespace {

namespace fs = std::filesystem;
using testsupport::quote;
using testsupport::runTool;

TEST(ExitCodes, TheToolPrintsTheTableAndItsVersion) {
    const auto help = runTool("--help");
    EXPECT_EQ(help.exitCode, 0);
    EXPECT_NE(help.out.find(cli::exitCodesHelp()), std::string::npos) << help.out;
    for (const cli::ExitCode& e : cli::kExitCodes)
        EXPECT_NE(help.out.find(e.meaning), std::string::npos) << e.code;
    const auto version = runTool("--version");
    EXPECT_EQ(version.exitCode, 0);
    EXPECT_EQ(version.out, std::string("hotgauge ") + HOTGAUGE_VERSION + "\n");
}

// systemd restarts the daemon after any failure but those only an edit cures.
TEST(ExitCodes, TheUnitRetriesExactlyWhatARestartMayCure) {
    std::ifstream unit(testsupport::kSourceDir + "/systemd/hotgauged.service");
    std::set<int> listed;
    for (std::string line; std::getline(unit, line);) {
        if (line.rfind("RestartPreventExitStatus=", 0) != 0) continue;
        std::istringstream codes(line.substr(line.find('=') + 1));
        for (int c; codes >> c;) listed.insert(c);
    }
    std::set<int> want;
    for (const cli::ExitCode& e : cli::kExitCodes)
        if (e.code != cli::kExitOk && !e.restartMayCure) want.insert(e.code);
    EXPECT_EQ(listed, want);
    EXPECT_EQ(want, (std::set<int>{64, 65, 78}));
}

// Each kind of error is one row of the table, and no two kinds share a code.
TEST(ExitCodes, EveryErrorKindEndsWithItsOwnCodeOfTheTable) {
    const std::pair<ErrorKind, int> kinds[] = {
        {ErrorKind::Failure, 1},  {ErrorKind::Usage, 64},      {ErrorKind::Data, 65},
        {ErrorKind::NoInput, 66}, {ErrorKind::CantCreate, 73}, {ErrorKind::Config, 78},
    };
    std::set<int> table, seen;
    for (const cli::ExitCode& e : cli::kExitCodes) table.insert(e.code);
    for (const auto& [kind, code] : kinds) {
        EXPECT_EQ(cli::exitCode(kind), code);
        EXPECT_EQ(table.count(cli::exitCode(kind)), 1u) << code;
        EXPECT_TRUE(seen.insert(cli::exitCode(kind)).second) << code;
    }
    // Every code but 0 is some kind's.
    seen.insert(cli::kExitOk);
    EXPECT_EQ(seen, table);
}

TEST(ExitCodes, MetricsTellsAMissingImageFromAnUndecodableOne) {
    const std::string dir = testsupport::freshTempDir("exit_codes");
    const cv::Mat img(32, 32, CV_8U, cv::Scalar(100));
    ASSERT_TRUE(cv::imwrite(dir + "/a.png", img));
    std::ofstream(dir + "/broken.png") << "not a png at all";
    const std::string a = quote(dir + "/a.png");
    const auto missing = runTool("metrics " + a + " " + a + " " + quote(dir + "/gone.png"));
    EXPECT_EQ(missing.exitCode, cli::kExitNoInput) << missing.err;
    const auto broken = runTool("metrics " + a + " " + a + " " + quote(dir + "/broken.png"));
    EXPECT_EQ(broken.exitCode, cli::kExitDataErr) << broken.err;
    EXPECT_NE(broken.err.find("broken.png"), std::string::npos) << broken.err;
    const auto fuse =
        runTool("fuse " + a + " " + quote(dir + "/broken.png") + " --out " + quote(dir + "/f.png"));
    EXPECT_EQ(fuse.exitCode, cli::kExitDataErr) << fuse.err;
    // The help says so.
    const auto help = runTool("metrics --help");
    EXPECT_NE(help.out.find("65 an image that cannot be decoded"), std::string::npos) << help.out;
    fs::remove_all(dir);
}

}  // namespace
}  // namespace hotgauge
