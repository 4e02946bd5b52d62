// Setpoints as YAML.
#include "config/setpoints_file.h"

#include <yaml-cpp/yaml.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>
#include <vector>

namespace hotgauge::config {

std::string renderSetpointsYaml(const Setpoints& s) {
    char buf[512];
    // %.17g: every double reads back exactly.
    std::snprintf(
        buf, sizeof buf,
        "# hotgauge setpoints, as the PLC last wrote them (Modbus registers 100-108); written by hotgauged.\n"
        "format: hotgauge-setpoints\nversion: 1\nnominal_mm: %.17g\ntolerance_minus_mm: %.17g\n"
        "tolerance_plus_mm: %.17g\nwarning_fraction: %.17g\nproduct_id: %d\n",
        s.nominalMm, s.toleranceMinusMm, s.tolerancePlusMm, s.warningFraction, s.productId);
    return buf;
}

namespace {

// Numbers as the config reads them (config.cpp): a plain scalar only (a quoted "150" is a string
// by YAML's rules, usually a hand edit's mistake), the whole text a finite number.
bool plainScalar(const YAML::Node& v) {
    const std::string& tag = v.Tag();
    return tag == "?" || tag == "tag:yaml.org,2002:int" || tag == "tag:yaml.org,2002:float";
}

std::optional<double> strictReal(const std::string& text) {
    const char* begin = text.data();
    const char* end = begin + text.size();
    if (begin != end && *begin == '+') ++begin;
    double v = 0;
    const auto res = std::from_chars(begin, end, v, std::chars_format::general);
    if (res.ec != std::errc() || res.ptr != end || begin == end || !std::isfinite(v)) return std::nullopt;
    return v;
}

std::optional<long long> strictInteger(const std::string& text) {
    const char* begin = text.data();
    const char* end = begin + text.size();
    if (begin != end && *begin == '+') ++begin;
    long long v = 0;
    const auto res = std::from_chars(begin, end, v, 10);
    if (res.ec != std::errc() || res.ptr != end || begin == end) return std::nullopt;
    return v;
}

}  // namespace

SetpointsResult parseSetpointsYaml(const std::string& text, const std::string& name) {
    SetpointsResult r;
    auto at = [&](const YAML::Mark& m, const std::string& key, const std::string& why) {
        r.error = name + ":" + std::to_string(m.line + 1) + ":" + std::to_string(m.column + 1) + ": " + key +
                  ": " + why;
        return r;
    };
    try {
        const std::vector<YAML::Node> docs = YAML::LoadAll(text);
        if (docs.size() != 1) return at(YAML::Mark(), "(top)", "expected one YAML document");
        const YAML::Node& doc = docs[0];
        if (!doc.IsMap()) return at(doc.Mark(), "(top)", "expected a mapping of setpoint keys");
        Setpoints s;
        const std::map<std::string, double*> reals = {{"nominal_mm", &s.nominalMm},
                                                      {"tolerance_minus_mm", &s.toleranceMinusMm},
                                                      {"tolerance_plus_mm", &s.tolerancePlusMm},
                                                      {"warning_fraction", &s.warningFraction}};
        std::map<std::string, int> seen;  // key -> line
        // The pairs, not doc[key]: yaml-cpp keeps duplicate keys and a lookup returns the first.
        for (const auto& kv : doc) {
            if (!kv.first.IsScalar()) return at(kv.first.Mark(), "(key)", "a key must be a plain name");
            const std::string key = kv.first.Scalar();
            const int line = kv.first.Mark().line + 1;
            if (auto first = seen.find(key); first != seen.end())
                return at(kv.first.Mark(), key,
                          "duplicate key (first at line " + std::to_string(first->second) + ")");
            seen.emplace(key, line);
            const YAML::Node& v = kv.second;
            if (!v.IsScalar()) return at(v.Mark(), key, "expected a single value");
            const std::string& t = v.Scalar();
            if (key == "format") {
                if (t != "hotgauge-setpoints") return at(v.Mark(), key, "not a hotgauge setpoints file");
                continue;
            }
            if (!plainScalar(v)) return at(v.Mark(), key, "expected a number, got a quoted string");
            if (key == "version") {
                if (strictInteger(t) != 1) return at(v.Mark(), key, "this build reads version 1");
            } else if (auto it = reals.find(key); it != reals.end()) {
                const std::optional<double> d = strictReal(t);
                if (!d) return at(v.Mark(), key, "expected a finite number");
                *it->second = *d;
            } else if (key == "product_id") {
                const std::optional<long long> n = strictInteger(t);
                if (!n || *n < 0 || *n > 65535)
                    return at(v.Mark(), key, "expected an integer from 0 to 65535");
                s.productId = static_cast<int>(*n);
            } else {
                return at(kv.first.Mark(), key, "unknown key");
            }
        }
        for (const char* k : {"format", "version", "nominal_mm", "tolerance_minus_mm", "tolerance_plus_mm",
                              "warning_fraction", "product_id"})
            if (!seen.count(k)) return at(doc.Mark(), k, "missing");
        if (std::string why = checkSetpoints(s); !why.empty()) return at(doc.Mark(), "(setpoints)", why);
        r.setpoints = s;
    } catch (const YAML::Exception& e) {
        return at(e.mark, "(yaml)", e.msg);
    }
    return r;
}

}  // namespace hotgauge::config
