// Declarative option parsing and help text for the hotgauge subcommands.
#include "common/args.h"

#include <algorithm>
#include <charconv>
#include <cmath>

#include "common/exit_codes.h"
#include "io/log.h"

namespace hotgauge::cli {

ArgParser::ArgParser(std::string command, std::string usage, std::string about, std::string epilog,
                     std::string program)
    : command_(command.empty() ? program : program + " " + command),
      usage_(std::move(usage)),
      about_(std::move(about)),
      epilog_(std::move(epilog)),
      program_(std::move(program)) {}

void ArgParser::text(const std::string& name, const std::string& metavar, std::string* out,
                     const std::string& help, bool required) {
    options_.push_back({name, metavar, help, false, required, false, false,
                        [out](const std::string& v) {
                            *out = v;
                            return true;
                        },
                        "a value"});
}

void ArgParser::number(const std::string& name, const std::string& metavar, double* out,
                       const std::string& help) {
    options_.push_back({name, metavar, help, false, false, false, false,
                        [out](const std::string& v) {
                            double x = 0;
                            const auto r = std::from_chars(v.data(), v.data() + v.size(), x);
                            if (r.ec != std::errc() || r.ptr != v.data() + v.size() || !std::isfinite(x))
                                return false;
                            *out = x;
                            return true;
                        },
                        "a finite number"});
}

void ArgParser::integer(const std::string& name, const std::string& metavar, std::int64_t* out,
                        const std::string& help, std::int64_t min, std::int64_t max) {
    options_.push_back({name, metavar, help, false, false, false, false,
                        [out, min, max](const std::string& v) {
                            std::int64_t x = 0;
                            const auto r = std::from_chars(v.data(), v.data() + v.size(), x);
                            if (r.ec != std::errc() || r.ptr != v.data() + v.size() || x < min || x > max)
                                return false;
                            *out = x;
                            return true;
                        },
                        "a whole number from " + std::to_string(min) + " to " + std::to_string(max)});
}

void ArgParser::flag(const std::string& name, bool* out, const std::string& help) {
    options_.push_back({name, "", help, true, false, false, false,
                        [out](const std::string&) {
                            *out = true;
                            return true;
                        },
                        ""});
}

void ArgParser::size(const std::string& name, const std::string& metavar, int* width, int* height,
                     const std::string& help, int min, int max) {
    options_.push_back({name, metavar, help, false, false, false, false,
                        [width, height, min, max](const std::string& v) {
                            const size_t x = v.find('x');
                            if (x == std::string::npos) return false;
                            int w = 0, h = 0;
                            const char* mid = v.data() + x;
                            const char* end = v.data() + v.size();
                            if (std::from_chars(v.data(), mid, w).ptr != mid) return false;
                            if (std::from_chars(mid + 1, end, h).ptr != end) return false;
                            if (w < min || h < min || w > max || h > max) return false;
                            *width = w;
                            *height = h;
                            return true;
                        },
                        "WIDTHxHEIGHT, each from " + std::to_string(min) + " to " + std::to_string(max)});
}

void ArgParser::version(std::string line) { version_ = std::move(line); }

void ArgParser::positional(const std::string& metavar, std::string* out, const std::string& help,
                           bool required) {
    options_.push_back({metavar, metavar, help, false, required, false, true,
                        [out](const std::string& v) {
                            *out = v;
                            return true;
                        },
                        "a value"});
}

int ArgParser::fail(int code, const std::string& message) const {
    std::fprintf(stderr, "%s%s: %s\n", io::errorLinePrefix(), command_.c_str(), message.c_str());
    return code;
}

int ArgParser::fail(const Error& error) const { return fail(exitCode(error.kind), error.text); }

int ArgParser::parse(const std::vector<std::string>& args) {
    auto usage = [&](const std::string& why) {
        return fail(kExitUsage, why + " (see '" + command_ + " --help')");
    };
    size_t nextPositional = 0;
    for (size_t i = 0; i < args.size(); ++i) {
        const std::string& a = args[i];
        if (a == "--help" || a == "-h") {
            printHelp(stdout);
            return kExitOk;
        }
        if (a == "--version" && !version_.empty()) {
            std::printf("%s\n", version_.c_str());
            return kExitOk;
        }
        Option* opt = nullptr;
        if (a.size() > 2 && a.rfind("--", 0) == 0) {
            for (Option& o : options_)
                if (!o.positional && o.name == a) opt = &o;
            if (!opt) return usage("unknown option '" + a + "'");
        } else {
            size_t seenPositional = 0;
            for (Option& o : options_) {
                if (!o.positional) continue;
                if (seenPositional++ == nextPositional) {
                    opt = &o;
                    break;
                }
            }
            if (!opt) return usage("unexpected argument '" + a + "'");
            ++nextPositional;
            opt->seen = true;
            opt->set(a);
            continue;
        }
        if (opt->seen) return usage(a + " given twice");
        opt->seen = true;
        if (opt->isFlag) {
            opt->set("");
            continue;
        }
        if (i + 1 >= args.size()) return usage(a + " needs " + opt->metavar);
        const std::string& v = args[++i];
        if (!opt->set(v)) return usage(a + " takes " + opt->expects + ", not '" + v + "'");
    }
    for (const Option& o : options_)
        if (o.required && !o.seen)
            return usage((o.positional ? o.metavar : o.name + " " + o.metavar) + " is required");
    return -1;
}

bool ArgParser::given(const std::string& name) const {
    for (const Option& o : options_)
        if (o.name == name) return o.seen;
    return false;
}

void ArgParser::printHelp(std::FILE* out) const {
    std::fprintf(out, "usage: %s %s\n\n%s\n", program_.c_str(), usage_.c_str(), about_.c_str());
    bool anyPositional = false;
    for (const Option& o : options_) anyPositional |= o.positional;
    if (anyPositional) {
        std::fprintf(out, "\narguments:\n");
        for (const Option& o : options_)
            if (o.positional) std::fprintf(out, "  %-24s  %s\n", o.metavar.c_str(), o.help.c_str());
    }
    int width = 8;
    for (const Option& o : options_)
        width = std::max(width, static_cast<int>(o.name.size() + 1 + o.metavar.size()));
    std::fprintf(out, "\noptions:\n");
    for (const Option& o : options_) {
        if (o.positional) continue;
        const std::string lhs = o.isFlag ? o.name : o.name + " " + o.metavar;
        std::fprintf(out, "  %-*s  %s%s\n", width, lhs.c_str(), o.help.c_str(),
                     o.required ? " (required)" : "");
    }
    std::fprintf(out, "  %-*s  %s\n", width, "--help", "this text");
    if (!version_.empty())
        std::fprintf(out, "  %-*s  %s\n", width, "--version", "print the version and exit");
    if (!epilog_.empty()) std::fprintf(out, "\n%s\n", epilog_.c_str());
}

}  // namespace hotgauge::cli
