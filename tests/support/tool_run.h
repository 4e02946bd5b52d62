// Running the built `hotgauge` binary from a test as a user would, capturing exit code and output.
#pragma once

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <string>

#include "tests/support/files.h"

namespace hotgauge::testsupport {

// The project's source tree (tests read config/, tests/ data in place).
inline const std::string kSourceDir = HOTGAUGE_SOURCE_DIR;

struct ToolRun {
    int exitCode = -1;
    std::string out;
    std::string err;
};

// Single-quotes a string for the shell.
inline std::string quote(const std::string& s) {
    std::string q = "'";
    for (char ch : s) q += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
    return q + "'";
}

// Runs a shell command line; the streams go through files named after the running test and process.
inline ToolRun runCommand(const std::string& commandLine) {
    // Outside a test (SetUpTestSuite) there is no test info: name the files after the suite step.
    const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
    const ::testing::TestSuite* suite = ::testing::UnitTest::GetInstance()->current_test_suite();
    const std::string base = ::testing::TempDir() + "hotgauge_" +
                             (info ? std::string(info->test_suite_name()) + "_" + info->name()
                                   : std::string(suite ? suite->name() : "setup") + "_setup") +
                             "_" + std::to_string(::getpid());  // two checkouts' tests run at once
    const std::string command = commandLine + " >" + quote(base + ".out") + " 2>" + quote(base + ".err");
    const int status = std::system(command.c_str());
    ToolRun r;
    r.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = readText(base + ".out");
    r.err = readText(base + ".err");
    return r;
}

// Runs HOTGAUGE_TOOL with `args` (already shell-quoted where needed).
inline ToolRun runTool(const std::string& args) { return runCommand(quote(HOTGAUGE_TOOL) + " " + args); }

}  // namespace hotgauge::testsupport
