// Command-line options of one `hotgauge` subcommand or of `hotgauged`: declared once, parsed, and
// printed as --help.
#pragma once

#include <cstdint>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "core/error.h"

namespace hotgauge::cli {

class ArgParser {
  public:
    // `usage` is the synopsis after "usage: PROGRAM "; `about` a paragraph for --help;
    // `epilog` is printed after the options (exit codes, examples). Messages start with
    // "PROGRAM COMMAND: " (the daemon has no command: "hotgauged: ").
    ArgParser(std::string command, std::string usage, std::string about, std::string epilog,
              std::string program = "hotgauge");

    void text(const std::string& name, const std::string& metavar, std::string* out, const std::string& help,
              bool required = false);
    void number(const std::string& name, const std::string& metavar, double* out, const std::string& help);
    void integer(const std::string& name, const std::string& metavar, std::int64_t* out,
                 const std::string& help, std::int64_t min, std::int64_t max);
    void flag(const std::string& name, bool* out, const std::string& help);
    // "WxH", each from min to max (an image size, a board's inner corners).
    void size(const std::string& name, const std::string& metavar, int* width, int* height,
              const std::string& help, int min, int max);
    // `--version` prints `line` (e.g. "hotgauged 0.1.0") on stdout and parse() returns 0.
    void version(std::string line);
    // Positional arguments (in order); `required` of them must be present.
    void positional(const std::string& metavar, std::string* out, const std::string& help,
                    bool required = true);

    // Returns -1 when the command should run; otherwise the exit code to return (0 after
    // --help or --version, 64 after printing what is wrong with the command line).
    [[nodiscard]] int parse(const std::vector<std::string>& args);
    // Whether an option was given on the command line (to let it override a config value).
    [[nodiscard]] bool given(const std::string& name) const;
    void printHelp(std::FILE* out) const;
    // "hotgauge COMMAND: message" on stderr; returns `code` for `return fail(...)`.
    int fail(int code, const std::string& message) const;
    // The same for an error value: its text, and the exit code of its kind (exitCode).
    int fail(const Error& error) const;

  private:
    struct Option {
        std::string name, metavar, help;
        bool isFlag = false, required = false, seen = false, positional = false;
        std::function<bool(const std::string&)> set;  // false: the value is not acceptable
        std::string expects;                          // what a bad value should have been
    };
    std::string command_, usage_, about_, epilog_, program_, version_;
    std::vector<Option> options_;
};

}  // namespace hotgauge::cli
