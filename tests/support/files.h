// The files a test reads and writes whole, and the fresh folder it works in.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace hotgauge::testsupport {

// The whole file as it is on disk; empty when it cannot be read.
inline std::string readText(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

// Creates or truncates `path` to hold exactly `text`.
inline void writeText(const std::string& path, const std::string& text) {
    std::ofstream(path, std::ios::binary) << text;
}

// A CSV file as rows of fields (no quoting: the project's CSVs have none).
inline std::vector<std::vector<std::string>> readCsv(const std::string& path) {
    std::vector<std::vector<std::string>> rows;
    std::ifstream in(path);
    std::string line;
    while (std::getline(in, line)) {
        std::vector<std::string> f;
        std::stringstream ss(line);
        std::string x;
        while (std::getline(ss, x, ',')) f.push_back(x);
        rows.push_back(f);
    }
    return rows;
}

// An empty folder `hotgauge_<name>_<pid>` in the test temp dir, emptied first when a previous
// run left it: ctest runs cases side by side, each as its own process.
inline std::string freshTempDir(const std::string& name) {
    const std::string dir = ::testing::TempDir() + "hotgauge_" + name + "_" + std::to_string(::getpid());
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    return dir;
}

// The running test's name, for a folder of its own within a suite's.
inline std::string currentTestName() {
    const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
    return info ? info->name() : "setup";
}

}  // namespace hotgauge::testsupport
