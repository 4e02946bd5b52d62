// The state dir's file handling (io/atomic_file.h) and the escaping of quoted input in log lines
// (io/printable.h): a usable folder checked at start, stale temporaries cleaned, damaged files kept
// aside under numbered names (bounded), control characters never reaching a log line raw.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "io/atomic_file.h"
#include "io/printable.h"
#include "tests/support/files.h"

namespace hotgauge::io {
namespace {

namespace fs = std::filesystem;

TEST(Printable, ControlCharactersAreEscapedPrintableTextIsNot) {
    EXPECT_EQ(printable("nominal_mm"), "nominal_mm");
    EXPECT_EQ(printable("a\nb\rc\td"), "a\\nb\\rc\\td");
    EXPECT_EQ(printable("x\n2026-12-19 03:00:00.000 error [plc] forged"),
              "x\\n2026-12-19 03:00:00.000 error [plc] forged");
    EXPECT_EQ(printable("\x1b[31mred"), "\\x1B[31mred");
    EXPECT_EQ(printable(std::string("nul\0x", 5)), "nul\\x00x");
    EXPECT_EQ(printable("back\\slash"), "back\\\\slash");  // so an escape in the input cannot pass for ours
    EXPECT_EQ(printable("\x7f"), "\\x7F");
    EXPECT_EQ(printable("Messstelle Stra\xc3\x9f"
                        "e \xe2\x82\xac"),
              "Messstelle Stra\xc3\x9f"
              "e \xe2\x82\xac");  // UTF-8
    EXPECT_EQ(printable("\xc2\x9b"
                        "2J"),
              "\\xC2\\x9B2J");                       // C1 CSI
    EXPECT_EQ(printable("\xff\xc3"), "\\xFF\\xC3");  // not UTF-8, cut sequence
}

TEST(StateDir, UsableFolderIsMadeAFileOrAnUnwritablePlaceIsNamed) {
    const std::string d = testsupport::freshTempDir("state_check");
    EXPECT_EQ(checkWritableDirectory(d + "/new/state"), "");
    EXPECT_TRUE(fs::is_directory(d + "/new/state"));
    EXPECT_TRUE(fs::is_empty(d + "/new/state"));  // the probe is gone
    std::ofstream(d + "/afile") << "x";
    std::string e = checkWritableDirectory(d + "/afile");
    EXPECT_NE(e.find(d + "/afile is not a folder"), std::string::npos) << e;
    e = checkWritableDirectory(d + "/afile/sub");
    EXPECT_NE(e.find("cannot create the folder " + d + "/afile/sub"), std::string::npos) << e;
    fs::remove_all(d);
}

TEST(StateDir, StaleTemporariesAreRemovedOursAndOthersStay) {
    const std::string d = testsupport::freshTempDir("state_tmp");
    const std::string path = d + "/setpoints.yaml";
    for (const std::string n : {"setpoints.yaml.tmp.12345", "setpoints.yaml.tmp.7", "setpoints.yaml.tmp.x1",
                                "other.yaml.tmp.12", "setpoints.yaml"})
        std::ofstream(d + "/" + n) << "x";
    const std::string ours = "setpoints.yaml.tmp." + std::to_string(::getpid());
    std::ofstream(d + "/" + ours) << "x";
    EXPECT_EQ(removeStaleTemporaries(path).size(), 2u);
    EXPECT_FALSE(fs::exists(d + "/setpoints.yaml.tmp.12345"));
    EXPECT_FALSE(fs::exists(d + "/setpoints.yaml.tmp.7"));
    for (const std::string n : {"setpoints.yaml.tmp.x1", "other.yaml.tmp.12", "setpoints.yaml"})
        EXPECT_TRUE(fs::exists(d + "/" + n)) << n;
    EXPECT_TRUE(fs::exists(d + "/" + ours));
    fs::remove_all(d);
}

TEST(StateDir, DamagedFilesAreKeptAsideNumberedAndBounded) {
    const std::string d = testsupport::freshTempDir("state_bad");
    const std::string path = d + "/setpoints.yaml";
    std::string err;
    for (int i = 1; i <= 5; ++i) {
        std::ofstream(path) << "damaged " << i;
        EXPECT_EQ(moveAside(path, 3, err), path + ".bad." + std::to_string(i)) << err;
        EXPECT_FALSE(fs::exists(path));
    }
    // The newest three stay, each with its own content; nothing was overwritten.
    EXPECT_FALSE(fs::exists(path + ".bad.1"));
    EXPECT_FALSE(fs::exists(path + ".bad.2"));
    for (int i = 3; i <= 5; ++i) {
        std::ifstream in(path + ".bad." + std::to_string(i));
        std::string text;
        std::getline(in, text);
        EXPECT_EQ(text, "damaged " + std::to_string(i));
    }
    EXPECT_EQ(moveAside(path, 3, err), "");  // nothing to move
    EXPECT_NE(err.find("cannot rename " + path), std::string::npos) << err;
    fs::remove_all(d);
}

}  // namespace
}  // namespace hotgauge::io
