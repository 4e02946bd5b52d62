// Declarative option parsing and help text for the hotgauge subcommands.
#include "tools/args.h"

#include <charconv>
#include <cmath>

#include "tools/commands.h"

namespace hotgauge::tools {

ArgParser::ArgParser(std::string command, std::string usage, std::string about, std::string epilog)
    : command_(std::move(command)), usage_(std::move(usage)), about_(std::move(about)), epilog_(std::move(epilog)) {}

void ArgParser::text(const std::string& name, const std::string& metavar, std::string* out, const std::string& help,
                     bool required) {
    options_.push_back({name, metavar, help, false, required, false, false,
                        [out](const std::string& v) {
                            *out = v;
                            return true;
                        },
                        "a value"});
}

void ArgParser::number(const std::string& name, const std::string& metavar, double* out, const std::string& help) {
    options_.push_back({name, metavar, help, false, false, false, false,
                        [out](const std::string& v) {
                            double x = 0;
                            const auto r = std::from_chars(v.data(), v.data() + v.size(), x);
                            if (r.ec != std::errc() || r.ptr != v.data() + v.size() || !std::isfinite(x)) return false;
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
                            if (r.ec != std::errc() || r.ptr != v.data() + v.size() || x < min || x > max) return false;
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

void ArgParser::positional(const std::string& metavar, std::string* out, const std::string& help, bool required) {
    options_.push_back({metavar, metavar, help, false, required, false, true,
                        [out](const std::string& v) {
                            *out = v;
                            return true;
                        },
                        "a value"});
}

int ArgParser::fail(int code, const std::string& message) const {
    std::fprintf(stderr, "hotgauge %s: %s\n", command_.c_str(), message.c_str());
    return code;
}

int ArgParser::parse(const std::vector<std::string>& args) {
    auto usage = [&](const std::string& why) {
        return fail(kExitUsage, why + " (see 'hotgauge " + command_ + " --help')");
    };
    size_t nextPositional = 0;
    for (size_t i = 0; i < args.size(); ++i) {
        const std::string& a = args[i];
        if (a == "--help" || a == "-h") {
            printHelp(stdout);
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
        if (o.required && !o.seen) return usage((o.positional ? o.metavar : o.name + " " + o.metavar) + " is required");
    return -1;
}

bool ArgParser::given(const std::string& name) const {
    for (const Option& o : options_)
        if (o.name == name) return o.seen;
    return false;
}

void ArgParser::printHelp(std::FILE* out) const {
    std::fprintf(out, "usage: hotgauge %s\n\n%s\n", usage_.c_str(), about_.c_str());
    bool anyPositional = false;
    for (const Option& o : options_) anyPositional |= o.positional;
    if (anyPositional) {
        std::fprintf(out, "\narguments:\n");
        for (const Option& o : options_)
            if (o.positional) std::fprintf(out, "  %-24s %s\n", o.metavar.c_str(), o.help.c_str());
    }
    std::fprintf(out, "\noptions:\n");
    for (const Option& o : options_) {
        if (o.positional) continue;
        const std::string lhs = o.isFlag ? o.name : o.name + " " + o.metavar;
        std::fprintf(out, "  %-24s %s%s\n", lhs.c_str(), o.help.c_str(), o.required ? " (required)" : "");
    }
    std::fprintf(out, "  %-24s %s\n", "--help", "this text");
    if (!epilog_.empty()) std::fprintf(out, "\n%s\n", epilog_.c_str());
}

}  // namespace hotgauge::tools
