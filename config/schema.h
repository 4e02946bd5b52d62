// The config schema: one table per section (key, unit, range, meaning, where the value lives)
// and the cross-field rules. Parsing, validation, print-config and the docs all read it.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "config/config.h"

namespace hotgauge::config {

enum class ValueType { Real, Integer, Choice, Text };  // Text: a free string (a path)

// Interval of accepted values; an open end excludes its bound ("(0, 1000]").
struct Range {
    double min = 0.0;
    double max = 0.0;
    bool minOpen = false;
    bool maxOpen = false;
};

// Where one key's value lives inside a Config.
using ValueRef = std::variant<double*, int*, std::int64_t*, std::uint64_t*, std::string*>;

struct FieldInfo {
    std::string key;   // as written in YAML: "diameter_mm"
    std::string path;  // dotted from the top: "synthetic.bar.diameter_mm"
    ValueType type = ValueType::Real;
    std::string unit;                  // "mm", "px", ...; empty when dimensionless
    Range range;                       // for Real and Integer
    std::vector<std::string> choices;  // for Choice (a string key without choices is Text)
    bool required = false;
    std::string description;
    // The value inside `config`; the section must exist (see SectionInfo::create).
    std::function<ValueRef(Config&)> bind;
};

struct SectionInfo {
    std::string path;  // "" for the top level, else dotted: "cameras.left.intrinsics"
    std::string key;   // last component of path
    std::string description;
    std::vector<FieldInfo> fields;
    std::vector<std::string> children;  // keys of the sub-sections, in file order
    // Optional sections exist only when the file has them (cameras.*.intrinsics).
    bool optional = false;
    std::function<bool(Config&)> present;  // optional sections only
    std::function<void(Config&)> create;   // optional sections only: make it, at its defaults
};

// A rule broken: the keys involved, most to blame first, and why. The error names the first of
// them the file sets (a key left at its default cannot be pointed at).
struct Violation {
    std::vector<std::string> paths;
    std::string reason;
};

struct RuleInfo {
    std::string description;  // one line for the docs
    std::function<std::optional<Violation>(const Config&)> check;
};

// Every section, parents before children, in the order print-config writes them.
[[nodiscard]] const std::vector<SectionInfo>& configSections();
[[nodiscard]] const SectionInfo* findSection(const std::string& path);
[[nodiscard]] const std::vector<RuleInfo>& configRules();

// Copies the station into the synthetic scene and fills derived fields (intrinsics' image size).
void deriveFields(Config& config);

// Value text as YAML and the docs show it; reals in the shortest form that reads back exactly.
[[nodiscard]] std::string formatValue(const ValueRef& ref);
[[nodiscard]] std::string formatReal(double value);
[[nodiscard]] std::string formatRange(const FieldInfo& field);  // "[0, 0.5)", "one of a, b"
[[nodiscard]] const char* typeName(ValueType type);
[[nodiscard]] bool inRange(const FieldInfo& field, double value);

}  // namespace hotgauge::config
