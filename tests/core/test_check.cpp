// HG_ASSERT: silent when its condition holds; otherwise one line naming the file, the meaning and
// the condition, then abort — also with NDEBUG defined (release builds), where assert() is gone.
#ifndef NDEBUG
#define NDEBUG 1  // as in the release build: HG_ASSERT must not depend on it
#endif
#include <gtest/gtest.h>

#include "core/check.h"

namespace hotgauge {
namespace {

TEST(HgAssert, IsSilentWhenItsConditionHoldsAndEvaluatesItOnce) {
    int evaluated = 0;
    HG_ASSERT(++evaluated == 1, "evaluated once");
    EXPECT_EQ(evaluated, 1);
}

TEST(HgAssert, AbortsNamingFileMeaningAndConditionEvenWithNdebug) {
    GTEST_FLAG_SET(death_test_style, "threadsafe");
    const int registers = 110;
    EXPECT_DEATH(
        HG_ASSERT(registers + 20 <= 110, "register block past the table"),
        "internal error \\(a bug, please report it\\): .*test_check\\.cpp:[0-9]+: register block past "
        "the table \\(registers \\+ 20 <= 110\\); aborting");
}

TEST(HgAssert, StartsItsLineWithTheConfiguredPrefix) {
    GTEST_FLAG_SET(death_test_style, "threadsafe");
    EXPECT_DEATH(
        {
            setAssertionLinePrefix("<3>");
            HG_ASSERT(false, "journal priority");
        },
        "<3>internal error");
}

}  // namespace
}  // namespace hotgauge
