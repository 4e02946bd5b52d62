// Loading a config: YAML text -> typed Config, checked key by key against the schema, then rule by rule.
#include "config/config.h"

#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>

#include "config/schema.h"

namespace hotgauge::config {
namespace {

// A config is a page of text; anything far bigger is a wrong path (a recording, a log).
constexpr std::uintmax_t kMaxFileBytes = 1 << 20;

struct Location {
    int line = 1;  // 1-based
    int column = 1;
};

Location toLocation(const YAML::Mark& mark) {
    // yaml-cpp counts from 0 and uses -1 for "no position"; clamp so a message always has one.
    return {std::max(mark.line, 0) + 1, std::max(mark.column, 0) + 1};
}

const char* nodeKind(const YAML::Node& node) {
    switch (node.Type()) {
        case YAML::NodeType::Map:
            return "a mapping";
        case YAML::NodeType::Sequence:
            return "a sequence";
        case YAML::NodeType::Scalar:
            return "a scalar";
        case YAML::NodeType::Null:
            return "an empty value";
        case YAML::NodeType::Undefined:
            break;
    }
    return "nothing";
}

// Echo of a user's value in a message, short enough to keep the message on one line.
std::string quoteValue(const std::string& text) {
    std::string out;
    for (char ch : text.substr(0, 40)) out += (ch == '\n' || ch == '\r' || ch == '\t') ? ' ' : ch;
    if (text.size() > 40) out += "...";
    return "'" + out + "'";
}

size_t editDistance(const std::string& a, const std::string& b) {
    std::vector<size_t> row(b.size() + 1);
    for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
    for (size_t i = 1; i <= a.size(); ++i) {
        size_t diagonal = row[0];
        row[0] = i;
        for (size_t j = 1; j <= b.size(); ++j) {
            const size_t above = row[j];
            row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
            diagonal = above;
        }
    }
    return row[b.size()];
}

// YAML 1.2 spells infinities and NaN .inf/.nan; strtod-style spellings are refused too.
bool looksNonFinite(std::string text) {
    std::transform(text.begin(), text.end(), text.begin(), [](unsigned char ch) { return std::tolower(ch); });
    if (!text.empty() && (text[0] == '+' || text[0] == '-')) text.erase(0, 1);
    return text == ".inf" || text == ".nan" || text == "inf" || text == "nan" || text == "infinity";
}

enum class NumberParse { Ok, NotANumber, NonFinite, OutOfRange };

NumberParse parseReal(const std::string& text, double& value) {
    if (looksNonFinite(text)) return NumberParse::NonFinite;
    const char* begin = text.data();
    const char* end = text.data() + text.size();
    if (begin != end && *begin == '+') ++begin;  // from_chars refuses a plus sign that YAML allows
    // from_chars would take "inf"/"nan" itself; those were refused above, hex needs chars_format::hex.
    const auto res = std::from_chars(begin, end, value, std::chars_format::general);
    if (res.ec == std::errc::result_out_of_range) return NumberParse::OutOfRange;
    if (res.ec != std::errc() || res.ptr != end || begin == end) return NumberParse::NotANumber;
    return std::isfinite(value) ? NumberParse::Ok : NumberParse::NonFinite;
}

NumberParse parseInteger(const std::string& text, std::int64_t& value) {
    const char* begin = text.data();
    const char* end = text.data() + text.size();
    if (begin != end && *begin == '+') ++begin;
    const auto res = std::from_chars(begin, end, value, 10);
    if (res.ec == std::errc::result_out_of_range) return NumberParse::OutOfRange;
    if (res.ec != std::errc() || res.ptr != end || begin == end) return NumberParse::NotANumber;
    return NumberParse::Ok;
}

// The first tab in a line's leading whitespace, up to line `lastLine` (0-based).
std::optional<Location> tabIndent(const std::string& text, int lastLine) {
    int line = 0;
    size_t start = 0;
    while (start < text.size() && line <= lastLine) {
        size_t end = text.find('\n', start);
        if (end == std::string::npos) end = text.size();
        for (size_t i = start; i < end && (text[i] == ' ' || text[i] == '\t'); ++i) {
            if (text[i] == '\t') return Location{line + 1, static_cast<int>(i - start) + 1};
        }
        start = end + 1;
        ++line;
    }
    return std::nullopt;
}

class Loader {
  public:
    explicit Loader(const std::string& name) : name_(name) {}

    [[nodiscard]] ConfigResult load(const std::string& text) {
        ConfigResult result;
        if (!loadInto(text)) {
            result.error = error_;
            return result;
        }
        result.config = std::make_shared<const Config>(std::move(config_));
        return result;
    }

  private:
    bool fail(Location where, const std::string& path, const std::string& reason) {
        error_ = name_ + ":" + std::to_string(where.line) + ":" + std::to_string(where.column) + ": " +
                 (path.empty() ? "" : path + ": ") + reason;
        return false;
    }

    bool loadInto(const std::string& text) {
        std::vector<YAML::Node> documents;
        try {
            documents = YAML::LoadAll(text);
        } catch (const YAML::DeepRecursion& e) {
            // yaml-cpp's own guard against stack exhaustion; its message is just "bad file".
            return fail(toLocation(e.mark), "", "syntax error: nesting too deep for the YAML parser");
        } catch (const YAML::Exception& e) {
            // yaml-cpp reports a tab indent as whatever it trips over next; name the real cause.
            if (const std::optional<Location> tab = tabIndent(text, e.mark.line))
                return fail(*tab, "", "syntax error: tab in indentation (YAML indents with spaces only)");
            return fail(toLocation(e.mark), "", "syntax error: " + e.msg);
        }
        try {
            if (documents.empty() || documents[0].IsNull())
                return fail({}, "",
                            "the file is empty; a config needs at least 'version: " +
                                std::to_string(kConfigVersion) + "'");
            if (documents.size() > 1)
                return fail(toLocation(documents[1].Mark()), "",
                            "a second YAML document ('---'); a config is one document");
            const YAML::Node& root = documents[0];
            if (!root.IsMap())
                return fail(toLocation(root.Mark()), "",
                            std::string("the top level must be a mapping of keys, not ") + nodeKind(root));
            config_ = defaultConfig();
            if (!parseSection(*findSection(""), root, toLocation(root.Mark()))) return false;
            deriveFields(config_);
            return checkRules();
        } catch (const YAML::Exception& e) {
            // Node access should not throw on a parsed tree; if it does, still name the place.
            return fail(toLocation(e.mark), "", "cannot read the YAML: " + e.msg);
        }
    }

    bool parseSection(const SectionInfo& section, const YAML::Node& node, Location where) {
        if (section.optional) section.create(config_);
        // An empty value ("steam:" with every key commented out) reads as an empty section.
        if (!node.IsNull() && !node.IsMap())
            return fail(toLocation(node.Mark()), section.path,
                        std::string("expected a mapping of keys, got ") + nodeKind(node));
        std::map<std::string, Location> seen;
        if (node.IsMap()) {
            // Iterating the pairs (not node[key]) is what shows duplicates: yaml-cpp 0.7 keeps every
            // pair of a mapping, while a lookup silently returns the first.
            for (const auto& pair : node) {
                const YAML::Node& keyNode = pair.first;
                const Location keyAt = toLocation(keyNode.Mark());
                if (!keyNode.IsScalar())
                    return fail(keyAt, section.path,
                                std::string("a key must be a plain name, not ") + nodeKind(keyNode));
                const std::string key = keyNode.Scalar();
                const std::string path = section.path.empty() ? key : section.path + "." + key;
                if (auto first = seen.find(key); first != seen.end())
                    return fail(keyAt, path,
                                "duplicate key (first set at line " + std::to_string(first->second.line) +
                                    ", column " + std::to_string(first->second.column) + ")");
                seen.emplace(key, keyAt);
                seen_[path] = keyAt;
                if (!parseEntry(section, key, path, pair.second, keyAt)) return false;
            }
        }
        for (const FieldInfo& f : section.fields) {
            if (f.required && !seen.count(f.key)) return fail(where, f.path, "required key is missing");
        }
        return true;
    }

    // Keys an earlier version read and this one does not, with what replaces them: an old site
    // config then says what to change instead of only "unknown key".
    static const char* retiredKey(const std::string& path) {
        static constexpr std::pair<std::string_view, const char*> kRetired[] = {
            {"measurement.max_radius_sensitivity_coefficient",
             "retired: the pair's diameter uncertainty decides now, measurement.max_diameter_sigma_mm "
             "(docs/accuracy.md, \"Uncertainty\"); remove the key"},
        };
        for (const auto& [old, instead] : kRetired)
            if (old == path) return instead;
        return nullptr;
    }

    bool parseEntry(const SectionInfo& section, const std::string& key, const std::string& path,
                    const YAML::Node& value, Location keyAt) {
        for (const FieldInfo& f : section.fields) {
            if (f.key == key) return parseField(f, value, keyAt);
        }
        for (const std::string& child : section.children) {
            if (child == key) return parseSection(*findSection(path), value, keyAt);
        }
        return fail(keyAt, path, "unknown key" + suggestion(section, key));
    }

    static std::string suggestion(const SectionInfo& section, const std::string& key) {
        if (const char* instead = retiredKey(section.path.empty() ? key : section.path + "." + key))
            return std::string("; ") + instead;
        std::vector<std::string> known;
        for (const FieldInfo& f : section.fields) known.push_back(f.key);
        known.insert(known.end(), section.children.begin(), section.children.end());
        std::string best;
        size_t bestDistance = std::max<size_t>(2, key.size() / 3) + 1;
        for (const std::string& k : known) {
            const size_t d = editDistance(key, k);
            if (d < bestDistance) {
                bestDistance = d;
                best = k;
            }
        }
        if (!best.empty()) return "; did you mean '" + best + "'?";
        // Right key, wrong section: say where it belongs when exactly one section has it.
        std::string home;
        int homes = 0;
        for (const SectionInfo& s : configSections()) {
            for (const FieldInfo& f : s.fields) {
                if (f.key == key) {
                    home = f.path;
                    ++homes;
                }
            }
        }
        if (homes == 1) return "; did you mean '" + home + "'?";
        std::string list;
        for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
        return list.empty() ? "" : " (known here: " + list + ")";
    }

    bool parseField(const FieldInfo& f, const YAML::Node& value, Location keyAt) {
        if (value.IsNull()) return fail(keyAt, f.path, "missing value");
        const Location valueAt = toLocation(value.Mark());
        const char* expected = f.type == ValueType::Integer ? "an integer"
                               : f.type == ValueType::Real  ? "a number"
                               : f.type == ValueType::Text  ? "a text (a path)"
                                                            : "a name";
        if (!value.IsScalar())
            return fail(valueAt, f.path, std::string("expected ") + expected + ", got " + nodeKind(value));
        const std::string& text = value.Scalar();
        const ValueRef ref = f.bind(config_);

        if (f.type == ValueType::Text) {
            *std::get<std::string*>(ref) = text;
            return true;
        }
        if (f.type == ValueType::Choice) {
            const auto it = std::find(f.choices.begin(), f.choices.end(), text);
            if (it == f.choices.end())
                return fail(valueAt, f.path, quoteValue(text) + " is not " + formatRange(f));
            std::get<ChoiceRef>(ref).set(static_cast<int>(it - f.choices.begin()));
            return true;
        }
        // Plain scalars carry the tag "?"; quoted and block scalars "!", and !!str its full tag.
        // A quoted number is a string by YAML's rules and usually a template's mistake, so refuse it.
        const std::string& tag = value.Tag();
        const bool plain = tag == "?" || tag == "tag:yaml.org,2002:int" || tag == "tag:yaml.org,2002:float";
        if (!plain)
            return fail(valueAt, f.path,
                        std::string("expected ") + expected + ", got the string " + quoteValue(text));

        double number = 0.0;
        if (f.type == ValueType::Integer) {
            std::int64_t integer = 0;
            const NumberParse p = parseInteger(text, integer);
            if (p == NumberParse::OutOfRange)
                return fail(valueAt, f.path, quoteValue(text) + " is outside " + formatRange(f));
            if (p != NumberParse::Ok) {
                double real = 0.0;
                const NumberParse asReal = parseReal(text, real);
                if (asReal == NumberParse::Ok || asReal == NumberParse::OutOfRange)
                    return fail(valueAt, f.path, "expected an integer, got " + quoteValue(text));
                if (asReal == NumberParse::NonFinite)
                    return fail(valueAt, f.path,
                                "expected an integer, got the non-finite " + quoteValue(text));
                return fail(valueAt, f.path, "expected an integer, got " + quoteValue(text));
            }
            number = static_cast<double>(integer);
            if (!inRange(f, number))
                return fail(valueAt, f.path, quoteValue(text) + " is outside " + formatRange(f));
            std::visit(
                [integer](const auto& target) {
                    using T = std::remove_pointer_t<std::decay_t<decltype(target)>>;
                    if constexpr (std::is_integral_v<T>) *target = static_cast<T>(integer);
                },
                ref);
            return true;
        }
        switch (parseReal(text, number)) {
            case NumberParse::Ok:
                break;
            case NumberParse::NonFinite:
                return fail(valueAt, f.path, quoteValue(text) + " is not a finite number");
            case NumberParse::OutOfRange:
                return fail(valueAt, f.path, quoteValue(text) + " is outside " + formatRange(f));
            case NumberParse::NotANumber:
                return fail(valueAt, f.path, "expected a number, got " + quoteValue(text));
        }
        if (!inRange(f, number))
            return fail(valueAt, f.path, quoteValue(text) + " is outside " + formatRange(f));
        *std::get<double*>(ref) = number;
        return true;
    }

    bool checkRules() {
        for (const RuleInfo& rule : configRules()) {
            const std::optional<Violation> v = rule.check(config_);
            if (!v) continue;
            const std::string path = blame(v->paths);
            return fail(where(path), path, v->reason);
        }
        return true;
    }

    // The key a broken rule is reported against: the first involved one the file sets, so the
    // message points at something the user wrote; else the first (all at their defaults).
    std::string blame(const std::vector<std::string>& paths) const {
        for (const std::string& p : paths) {
            if (seen_.count(p)) return p;
        }
        return paths.empty() ? "" : paths.front();
    }

    // Where a key is written, else its nearest enclosing section that is, else the file's top.
    Location where(std::string path) const {
        while (!path.empty()) {
            if (auto it = seen_.find(path); it != seen_.end()) return it->second;
            const auto dot = path.rfind('.');
            path = dot == std::string::npos ? "" : path.substr(0, dot);
        }
        return {};
    }

    const std::string& name_;
    Config config_;
    std::map<std::string, Location> seen_;  // dotted path -> where its key is written
    std::string error_;
};

}  // namespace

std::vector<std::string> changedKeys(const Config& a, const Config& b) {
    Config x = a, y = b;  // bind() takes a mutable config
    std::vector<std::string> out;
    for (const SectionInfo& section : configSections()) {
        if (section.optional && (section.present(x) || section.present(y)) &&
            section.present(x) != section.present(y)) {
            out.push_back(section.path);
            continue;
        }
        if (section.optional && !section.present(x)) continue;
        for (const FieldInfo& f : section.fields)
            if (formatValue(f.bind(x)) != formatValue(f.bind(y))) out.push_back(f.path);
    }
    return out;
}

Config defaultConfig() {
    Config config;
    deriveFields(config);
    return config;
}

ConfigResult loadConfigOrDefaults(const std::string& path) {
    if (!path.empty()) return loadConfigFile(path);
    return {std::make_shared<const Config>(defaultConfig()), {}};
}

measure::MeasureOptions measureOptions(const Config& c) {
    measure::MeasureOptions o = c.measurement.options;
    for (Side s : {Side::Left, Side::Right}) o.gamma[sideIndex(s)] = c.camera(s).responseGamma;
    return o;
}

bool operator==(const Config& a, const Config& b) {
    // Copies, because the schema's accessors hand out writable references.
    Config x = a;
    Config y = b;
    for (const SectionInfo& s : configSections()) {
        if (s.optional) {
            const bool inX = s.present(x);
            if (inX != s.present(y)) return false;
            if (!inX) continue;
        }
        for (const FieldInfo& f : s.fields) {
            const bool same = std::visit(
                [](const auto& p, const auto& q) {
                    using P = std::decay_t<decltype(p)>;
                    if constexpr (!std::is_same_v<P, std::decay_t<decltype(q)>>) {
                        return false;
                    } else if constexpr (std::is_same_v<P, ChoiceRef>) {
                        return p.get() == q.get();
                    } else {
                        return *p == *q;
                    }
                },
                f.bind(x), f.bind(y));
            if (!same) return false;
        }
    }
    return true;
}

ConfigResult loadConfigString(const std::string& text, const std::string& name) {
    try {
        return Loader(name).load(text);
    } catch (const std::exception& e) {
        // Out of memory and the like; config errors never get here.
        return ConfigResult{nullptr, name + ": cannot load: " + e.what()};
    }
}

ConfigResult loadConfigFile(const std::string& path) {
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec)) return {nullptr, path + ": cannot read: is a directory"};
    std::FILE* file = std::fopen(path.c_str(), "rb");
    if (!file) return {nullptr, path + ": cannot read: " + std::strerror(errno)};
    std::string text;
    char buf[65536];
    size_t n = 0;
    while ((n = std::fread(buf, 1, sizeof buf, file)) > 0) {
        text.append(buf, n);
        if (text.size() > kMaxFileBytes) {
            std::fclose(file);
            return {nullptr, path + ": cannot read: larger than " + std::to_string(kMaxFileBytes) +
                                 " bytes; is this really a config file?"};
        }
    }
    const bool readFailed = std::ferror(file) != 0;
    const int readErrno = errno;
    std::fclose(file);
    if (readFailed) return {nullptr, path + ": cannot read: " + std::strerror(readErrno)};
    return loadConfigString(text, path);
}

}  // namespace hotgauge::config
