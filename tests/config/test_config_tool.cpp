// `hotgauge check-config` / `print-config`: exit codes and output, run as a user would run them.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

#include "config/config.h"
#include "tests/support/tool_run.h"

namespace hotgauge::config {
namespace {

using testsupport::kSourceDir;

using testsupport::quote;
using testsupport::runTool;
using testsupport::ToolRun;

TEST(CheckConfig, GoodFileSaysOkAndExitsZero) {
    const std::string path = kSourceDir + "/config/hotgauge.yaml";
    const ToolRun r = runTool("check-config " + quote(path));
    EXPECT_EQ(r.exitCode, 0) << r.err;
    EXPECT_EQ(r.out, path + ": ok\n");
    EXPECT_EQ(r.err, "");
}

TEST(CheckConfig, BadFilePrintsTheErrorLineAndExits78) {
    const std::string path = kSourceDir + "/tests/config/bad/unknown_key_typo.yaml";
    const ToolRun r = runTool("check-config " + quote(path));
    EXPECT_EQ(r.exitCode, 78);
    EXPECT_EQ(r.out, "");
    EXPECT_EQ(r.err, path + ":5:5: synthetic.bar.diamter_mm: unknown key; did you mean 'diameter_mm'?\n");
}

TEST(CheckConfig, MissingFileExits78WithAClearMessage) {
    const std::string path = kSourceDir + "/tests/config/does_not_exist.yaml";
    const ToolRun r = runTool("check-config " + quote(path));
    EXPECT_EQ(r.exitCode, 78);
    EXPECT_EQ(r.err, path + ": cannot read: No such file or directory\n");
}

TEST(CheckConfig, UsageErrorsExit64) {
    EXPECT_EQ(runTool("check-config").exitCode, 64);
    EXPECT_EQ(runTool("check-config a.yaml b.yaml").exitCode, 64);
    EXPECT_EQ(runTool("check-config --verbose").exitCode, 64);
}

TEST(CheckConfig, HelpExplainsAndExitsZero) {
    const ToolRun r = runTool("check-config --help");
    EXPECT_EQ(r.exitCode, 0);
    EXPECT_NE(r.out.find("usage: hotgauge check-config FILE"), std::string::npos);
    EXPECT_NE(r.out.find("78"), std::string::npos);
}

TEST(PrintConfig, WithoutFilePrintsTheDefaults) {
    const ToolRun r = runTool("print-config");
    EXPECT_EQ(r.exitCode, 0) << r.err;
    EXPECT_EQ(r.out, renderConfigYaml(defaultConfig()));
}

TEST(PrintConfig, WithFilePrintsTheEffectiveConfig) {
    const std::string path = ::testing::TempDir() + "hotgauge_print_config_input.yaml";
    std::ofstream(path) << "version: 1\nsynthetic:\n  bar: {diameter_mm: 42.5}\n";
    const ToolRun r = runTool("print-config " + quote(path));
    EXPECT_EQ(r.exitCode, 0) << r.err;
    const ConfigResult printed = loadConfigString(r.out, "printed");
    ASSERT_TRUE(printed.ok()) << printed.error;
    EXPECT_EQ(printed.config->synthetic.bar.diameterMm, 42.5);
    EXPECT_NE(r.out.find("    diameter_mm: 42.5 "), std::string::npos);
}

TEST(PrintConfig, BadFileExits78) {
    const ToolRun r = runTool("print-config " + quote(kSourceDir + "/tests/config/bad/nan.yaml"));
    EXPECT_EQ(r.exitCode, 78);
    EXPECT_EQ(r.out, "");
    EXPECT_NE(r.err.find("synthetic.timing.fps_hz: '.nan' is not a finite number"), std::string::npos);
}

TEST(PrintConfig, ReferenceIsTheDocsMarkdown) {
    const ToolRun r = runTool("print-config --reference");
    EXPECT_EQ(r.exitCode, 0);
    EXPECT_EQ(r.out, configReferenceMarkdown());
}

TEST(PrintConfig, UsageErrorsExit64AndHelpExitsZero) {
    EXPECT_EQ(runTool("print-config a.yaml b.yaml").exitCode, 64);
    EXPECT_EQ(runTool("print-config --bogus").exitCode, 64);
    EXPECT_EQ(runTool("print-config --reference a.yaml").exitCode, 64);
    const ToolRun help = runTool("print-config --help");
    EXPECT_EQ(help.exitCode, 0);
    EXPECT_NE(help.out.find("usage: hotgauge print-config [FILE]"), std::string::npos);
}

}  // namespace
}  // namespace hotgauge::config
