// Text made from the schema: the commented YAML of print-config and the docs' key reference.
#include <sstream>

#include "config/config.h"
#include "config/schema.h"

namespace hotgauge::config {
namespace {

// Comments start in this column so a printed config reads as a table.
constexpr size_t kCommentColumn = 40;
constexpr size_t kWrapColumn = 100;

std::string fieldComment(const FieldInfo& f) {
    std::string c;
    if (f.required) c += "required, ";
    if (!f.unit.empty()) c += f.unit + ", ";
    return c + formatRange(f) + ": " + f.description;
}

// Section descriptions as comment lines, wrapped at word boundaries.
void writeWrappedComment(std::ostringstream& out, const std::string& indent, const std::string& text) {
    std::istringstream words(text);
    std::string word;
    std::string line;
    while (words >> word) {
        if (!line.empty() && indent.size() + 2 + line.size() + 1 + word.size() > kWrapColumn) {
            out << indent << "# " << line << "\n";
            line.clear();
        }
        line += (line.empty() ? "" : " ") + word;
    }
    if (!line.empty()) out << indent << "# " << line << "\n";
}

// Writes one section's keys and sub-sections. Absent optional sections are written commented
// out, with their defaults, so the printed file still shows every key there is.
void writeSection(std::ostringstream& out, Config& config, const SectionInfo& section, int depth,
                  bool commented) {
    const std::string indent(static_cast<size_t>(depth) * 2, ' ');
    const std::string lead = indent + (commented ? "# " : "");
    for (const FieldInfo& f : section.fields) {
        std::string line = lead + f.key + ": " + formatValue(f.bind(config));
        line.resize(std::max(line.size() + 1, kCommentColumn), ' ');
        out << line << "# " << fieldComment(f) << "\n";
    }
    for (const std::string& childKey : section.children) {
        const SectionInfo& child =
            *findSection(section.path.empty() ? childKey : section.path + "." + childKey);
        bool childCommented = commented;
        if (child.optional && !child.present(config)) {
            child.create(config);  // on our copy, for the defaults shown in the commented block
            childCommented = true;
        }
        if (depth == 0) out << "\n";
        writeWrappedComment(out, indent, child.description);
        out << indent << (childCommented ? "# " : "") << childKey << ":\n";
        writeSection(out, config, child, depth + 1, childCommented);
    }
}

std::string markdownCell(const std::string& text) {
    std::string out;
    for (char ch : text) {
        if (ch == '|') out += '\\';
        out += ch;
    }
    return out;
}

}  // namespace

std::string renderConfigYaml(const Config& config) {
    Config copy = config;  // the schema's accessors need a writable config
    std::ostringstream out;
    out << "# hotgauge configuration. Every key is listed with its unit (also in its name), its\n"
           "# accepted range and its meaning; docs/configuration.md is the full reference.\n"
           "# Validate with `hotgauge check-config FILE`; `hotgauge print-config FILE` shows the\n"
           "# effective config with every default filled in.\n\n";
    writeSection(out, copy, *findSection(""), 0, false);
    return out.str();
}

std::string configReferenceMarkdown() {
    Config defaults = defaultConfig();
    std::ostringstream out;
    out << kReferenceMarker << "\n\n"
        << "## Key reference\n\n"
           "Generated from the schema tables in `config/schema.cpp`. Ranges are intervals: `[a, b]`\n"
           "includes both ends, `(a, b]` excludes `a`, `[a, b)` excludes `b`. A key without a unit is\n"
           "dimensionless; its name says what it is (`_fraction`, `_count`, `_coefficient`,\n"
           "`_exponent`, or a distortion coefficient k1, k2, p1, p2, k3).\n";
    for (const SectionInfo& s : configSections()) {
        if (s.path.empty()) {
            out << "\n### Top level\n\n";
        } else {
            out << "\n### `" << s.path << "`\n\n";
        }
        out << s.description << "\n";
        if (s.fields.empty()) continue;
        if (s.optional) s.create(defaults);
        out << "\n| Key | Type | Unit | Default | Range | Description |\n"
               "|---|---|---|---|---|---|\n";
        for (const FieldInfo& f : s.fields) {
            out << "| `" << f.path << "` | " << typeName(f.type) << " | " << (f.unit.empty() ? "-" : f.unit)
                << " | ";
            if (f.required) {
                out << "required";
            } else {
                out << "`" << formatValue(f.bind(defaults)) << "`";
            }
            out << " | " << markdownCell(formatRange(f)) << " | " << markdownCell(f.description) << " |\n";
        }
    }
    out << "\n## Cross-field rules\n\n"
           "Checked after every key has been read, in this order; the error names the key to change.\n\n";
    for (const RuleInfo& r : configRules()) out << "- " << markdownCell(r.description) << "\n";
    return out.str();
}

}  // namespace hotgauge::config
