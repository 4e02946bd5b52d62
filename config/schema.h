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

// A choice key's enum inside a Config, seen as the position of its value in `names` (the enum's
// choiceNames table), so parsing, printing and comparing need not know the enum.
struct ChoiceRef {
    std::function<int()> get;
    std::function<void(int)> set;
    const std::vector<std::string>* names;
};

// Where one key's value lives inside a Config.
using ValueRef = std::variant<double*, int*, std::int64_t*, std::uint64_t*, std::string*, ChoiceRef>;

// The spellings of choiceNames(E), in its order: a choice key's `choices`.
template <class E>
[[nodiscard]] const std::vector<std::string>& choiceSpellings() {
    static const std::vector<std::string> names = [] {
        std::vector<std::string> out;
        for (const ChoiceName<E>& c : choiceNames(E{})) out.push_back(c.name);
        return out;
    }();
    return names;
}

template <class E>
[[nodiscard]] ChoiceRef choiceRef(E& value) {
    auto table = choiceNames(E{});
    return {[&value, table] {
                for (size_t i = 0; i < table.size(); ++i)
                    if (table[i].value == value) return static_cast<int>(i);
                return -1;
            },
            [&value, table](int i) { value = table[static_cast<size_t>(i)].value; }, &choiceSpellings<E>()};
}

struct FieldInfo {
    std::string key;   // as written in YAML: "diameter_mm"
    std::string path;  // dotted from the top: "synthetic.bar.diameter_mm"
    ValueType type = ValueType::Real;
    std::string unit;                  // "mm", "px", ...; empty when dimensionless
    Range range;                       // for Real and Integer
    std::vector<std::string> choices;  // for Choice: its enum's names, in their order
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
