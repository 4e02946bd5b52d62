// The setpoints file (STATE_DIR/setpoints.yaml) read as strictly as the config: what hotgauged
// writes reads back exactly; duplicates, quoted numbers, unknown or missing keys are refused with
// the place and the reason.
#include <gtest/gtest.h>

#include <string>

#include "config/setpoints_file.h"

namespace hotgauge::config {
namespace {

Setpoints product() {
    Setpoints s;
    s.nominalMm = 150.125;
    s.toleranceMinusMm = 0.5;
    s.tolerancePlusMm = 0.75;
    s.warningFraction = 0.6;
    s.productId = 42;
    return s;
}

std::string good() { return renderSetpointsYaml(product()); }

// The error for `text` ("" when it was accepted).
std::string errorOf(const std::string& text) {
    const SetpointsResult r = parseSetpointsYaml(text, "sp.yaml");
    EXPECT_EQ(r.setpoints.has_value(), r.error.empty());
    return r.error;
}

TEST(SetpointsFile, WhatIsWrittenReadsBackExactly) {
    const SetpointsResult r = parseSetpointsYaml(good(), "sp.yaml");
    ASSERT_TRUE(r.setpoints) << r.error;
    EXPECT_EQ(*r.setpoints, product());
}

TEST(SetpointsFile, DuplicateKeysAreRefusedNotLastWins) {
    const std::string e = errorOf(good() + "nominal_mm: 160\n");
    EXPECT_NE(e.find("sp.yaml:9:1: nominal_mm: duplicate key (first at line 4)"), std::string::npos) << e;
}

TEST(SetpointsFile, QuotedNumbersAreRefused) {
    std::string text = good();
    text.replace(text.find("product_id: 42"), 14, "product_id: \"42\"");
    EXPECT_NE(errorOf(text).find("product_id: expected a number, got a quoted string"), std::string::npos)
        << errorOf(text);
    text = good();
    text.replace(text.find("nominal_mm: "), 12, "nominal_mm: '");
    text.insert(text.find('\n', text.find("nominal_mm")), 1, '\'');
    EXPECT_NE(errorOf(text).find("nominal_mm: expected a number"), std::string::npos) << errorOf(text);
}

TEST(SetpointsFile, UnknownMissingAndNonsenseAreRefused) {
    EXPECT_NE(errorOf(good() + "nominal_in: 6\n").find("nominal_in: unknown key"), std::string::npos);
    std::string text = good();
    text.erase(text.find("product_id"));
    EXPECT_NE(errorOf(text).find("product_id: missing"), std::string::npos) << errorOf(text);
    text = good();
    text.replace(text.find("version: 1"), 10, "version: 2");
    EXPECT_NE(errorOf(text).find("version: this build reads version 1"), std::string::npos);
    text = good();
    text.replace(text.find("product_id: 42"), 14, "product_id: 4.5");
    EXPECT_NE(errorOf(text).find("product_id: expected an integer"), std::string::npos);
    text = good();
    text.replace(text.find("tolerance_plus_mm: "), 19, "tolerance_plus_mm: .nan #");
    EXPECT_NE(errorOf(text).find("tolerance_plus_mm: expected a finite number"), std::string::npos)
        << errorOf(text);
    EXPECT_NE(errorOf(good() + "---\n" + good()).find("one YAML document"), std::string::npos);
    EXPECT_NE(errorOf("nominal_mm: [1, 2]\n").find("expected a single value"), std::string::npos);
}

}  // namespace
}  // namespace hotgauge::config
