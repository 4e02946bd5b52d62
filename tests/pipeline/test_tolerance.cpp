// Tolerance alarms (debounce, hysteresis, latching, the warning band) and per-bar statistics
// (head and tail excluded, reset per bar) against hand-worked sequences.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>

#include "pipeline/tolerance.h"

namespace hotgauge::pipeline {
namespace {

Setpoints product() {
    Setpoints s;
    s.nominalMm = 190.0;
    s.toleranceMinusMm = 1.0;
    s.tolerancePlusMm = 2.0;
    s.warningFraction = 0.5;
    return s;
}

measure::Measurement validWithSigma(double sigmaMm) {
    measure::Measurement m;
    m.barPresent = m.valid = true;
    m.diameterMm = 190.0;
    m.diameterSigmaMm = sigmaMm;
    return m;
}

// A quarter of the smaller tolerance (minus 1.0, plus 2.0: 0.25 mm): above it refused with the
// figures, at or below it kept; a pair already not valid keeps its own reason.
TEST(SigmaRule, RefusesADiameterLessSureThanAQuarterOfTheSmallerTolerance) {
    const Setpoints sp = product();
    measure::Measurement kept = validWithSigma(0.25);
    EXPECT_FALSE(applySigmaRule(kept, sp));
    EXPECT_TRUE(kept.valid);
    EXPECT_TRUE(kept.invalidReason.empty());
    measure::Measurement refused = validWithSigma(0.31);
    EXPECT_TRUE(applySigmaRule(refused, sp));
    EXPECT_FALSE(refused.valid);
    EXPECT_EQ(refused.invalidReason, "sigma 0.310 mm > a quarter of the tolerance (0.250 mm)");
    EXPECT_EQ(refused.diameterMm, 190.0);  // the rest as the engine made it
    // The smaller side counts: plus 0.8 now, a quarter 0.2.
    Setpoints tight = sp;
    tight.tolerancePlusMm = 0.8;
    measure::Measurement m = validWithSigma(0.21);
    EXPECT_TRUE(applySigmaRule(m, tight));
    EXPECT_EQ(m.invalidReason, "sigma 0.210 mm > a quarter of the tolerance (0.200 mm)");
    // Already not valid: nothing to refuse, its reason stays.
    measure::Measurement other = validWithSigma(5.0);
    other.valid = false;
    other.invalidReason = "no bar in view";
    EXPECT_FALSE(applySigmaRule(other, sp));
    EXPECT_EQ(other.invalidReason, "no bar in view");
    // A valid diameter without an uncertainty cannot satisfy the rule.
    measure::Measurement unknown = validWithSigma(std::nan(""));
    EXPECT_TRUE(applySigmaRule(unknown, sp));
    EXPECT_FALSE(unknown.valid);
    EXPECT_EQ(unknown.invalidReason, "sigma unknown: cannot hold a quarter of the tolerance (0.250 mm)");
}

TEST(ToleranceAlarms, RaiseOnlyAfterTheDebounceCountOfConsecutiveValidMeasurements) {
    ToleranceAlarms a(AlarmOptions{3, 0.1, false});
    const Setpoints sp = product();
    EXPECT_EQ(a.update(true, 188.5, sp), 0u);
    EXPECT_EQ(a.update(true, 188.5, sp), 0u);
    EXPECT_EQ(a.update(true, 190.0, sp), 0u);  // back inside: the run starts again
    EXPECT_EQ(a.update(true, 188.5, sp), 0u);
    EXPECT_EQ(a.update(true, 188.5, sp), 0u);
    EXPECT_EQ(a.update(false, 0.0, sp), 0u);  // not valid: no news about the bar, run broken
    EXPECT_EQ(a.update(true, 188.5, sp), 0u);
    EXPECT_EQ(a.update(true, 188.5, sp), 0u);
    EXPECT_EQ(a.update(true, 188.5, sp), kUnder);  // third in a row
    EXPECT_EQ(a.state().active, kUnder);
    EXPECT_EQ(a.state().raisedCount, 1);
}

TEST(ToleranceAlarms, ClearOnlyInsideTheLimitByTheHysteresis) {
    ToleranceAlarms a(AlarmOptions{2, 0.2, false});
    Setpoints sp = product();  // over limit 192.0; hysteresis 0.2 x 2 mm = 0.4 mm: clears at <= 191.6
    sp.warningFraction = 1.0;  // no warning band in the way
    a.update(true, 192.5, sp);
    EXPECT_EQ(a.update(true, 192.5, sp), kOver);
    for (int i = 0; i < 5; ++i) EXPECT_EQ(a.update(true, 191.8, sp), 0u) << i;  // inside, but not by 0.4
    EXPECT_EQ(a.update(true, 191.5, sp), 0u);
    EXPECT_EQ(a.update(true, 191.5, sp), kOver);  // cleared after two well inside
    EXPECT_EQ(a.state().active, 0u);
}

TEST(ToleranceAlarms, LatchedAlarmsStayUntilAcknowledgedAndTheCauseIsGone) {
    ToleranceAlarms a(AlarmOptions{1, 0.0, true});
    const Setpoints sp = product();
    EXPECT_EQ(a.update(true, 188.0, sp), kUnder);
    EXPECT_EQ(a.update(true, 190.0, sp), 0u);  // cause gone, still latched
    EXPECT_EQ(a.state().active, kUnder);
    EXPECT_EQ(a.acknowledge(), kUnder);
    EXPECT_EQ(a.state().active, 0u);
    EXPECT_EQ(a.update(true, 188.0, sp), kUnder);
    EXPECT_EQ(a.acknowledge(), 0u);  // acknowledged while still under: stays
    EXPECT_EQ(a.state().active, kUnder);
    EXPECT_EQ(a.update(true, 190.0, sp), kUnder);  // and clears like an unlatched one
    EXPECT_EQ(a.state().raisedCount, 2);
}

// Register 19 counts alarms as the PLC sees them: one per status bit turning on. A latched alarm
// whose condition returns before it was acknowledged is still the same alarm to the PLC.
TEST(ToleranceAlarms, RaisedCountIsOnePerOnTransitionSeenLatchedOrNot) {
    const Setpoints sp = product();
    for (bool latched : {false, true}) {
        ToleranceAlarms a(AlarmOptions{1, 0.0, latched});
        unsigned ons = 0;
        unsigned shown = 0;
        // under, back, under, back, under: three rises of the condition
        for (double d : {188.0, 190.0, 188.0, 190.0, 188.0}) {
            a.update(true, d, sp);
            ons += std::popcount(a.state().active & ~shown);
            shown = a.state().active;
        }
        EXPECT_EQ(a.state().raisedCount, latched ? 1 : 3) << "latched " << latched;
        EXPECT_EQ(a.state().raisedCount, ons) << "latched " << latched;
        // Acknowledged once the cause is gone, the next rise is a new alarm in both modes.
        a.update(true, 190.0, sp);
        a.acknowledge();
        shown = a.state().active;
        EXPECT_EQ(shown, 0u);
        a.update(true, 188.0, sp);
        EXPECT_EQ(a.state().raisedCount, latched ? 2 : 4) << "latched " << latched;
    }
}

TEST(ToleranceAlarms, WarningBandIsBetweenTheWarningFractionAndTheTolerance) {
    ToleranceAlarms a(AlarmOptions{1, 0.0, false});
    const Setpoints sp = product();  // warning below 189.5 (down to 189.0) and above 191.0 (up to 192.0)
    EXPECT_EQ(a.update(true, 189.7, sp), 0u);
    EXPECT_EQ(a.update(true, 189.3, sp), kWarning);
    EXPECT_EQ(a.update(true, 188.9, sp), kWarning | kUnder);  // out of tolerance: alarm, not warning
    EXPECT_EQ(a.update(true, 191.5, sp), kWarning | kUnder);
    EXPECT_EQ(a.state().active, kWarning);
    EXPECT_EQ(a.update(true, 190.0, sp), kWarning);
}

TEST(Setpoints, NonsenseIsRefusedWithAReason) {
    EXPECT_EQ(checkSetpoints(product()), "");
    Setpoints s = product();
    s.nominalMm = 0;
    EXPECT_NE(checkSetpoints(s), "");
    s = product();
    s.toleranceMinusMm = -0.1;
    EXPECT_NE(checkSetpoints(s), "");
    s = product();
    s.tolerancePlusMm = std::nan("");
    EXPECT_NE(checkSetpoints(s), "");
    s = product();
    s.warningFraction = 1.5;
    EXPECT_NE(checkSetpoints(s), "");
    // -0.0 passes `< 0` but is no tolerance anyone means (it printed as "--0.000").
    for (double Setpoints::*field :
         {&Setpoints::toleranceMinusMm, &Setpoints::tolerancePlusMm, &Setpoints::warningFraction}) {
        s = product();
        s.*field = -0.0;
        EXPECT_NE(checkSetpoints(s), "");
        s.*field = 0.0;
        EXPECT_EQ(checkSetpoints(s), "");
    }
    s = product();
    s.productId = 70000;
    EXPECT_NE(checkSetpoints(s), "");
}

// A bar at 30 pairs/s for 10 s: head (first 1 s) at 200 mm, body at 190 mm, tail (last 1 s) at
// 180 mm, then gone. Only the body is counted, and a second bar starts afresh.
TEST(BarStatistics, HeadAndTailExcludedAndResetPerBar) {
    BarStatistics b(BarStatisticsOptions{3, 5, 1.0, 1.0});
    const std::int64_t dt = 33'333'333;
    std::int64_t t = 0;
    for (int i = 0; i < 20; ++i, t += dt) EXPECT_FALSE(b.update(t, false, false, 0, std::nan(""))) << i;
    int starts = 0;
    for (int i = 0; i < 300; ++i, t += dt) {
        const double s = i * dt * 1e-9;
        const double d = s < 1.0 ? 200.0 : s > 9.0 ? 180.0 : 190.0 + (i % 2 ? 0.1 : -0.1);
        // The uncertainty of each diameter: 0.02 mm in the body, 0.5 mm in the head and tail.
        starts += b.update(t, true, true, d, s < 1.0 || s > 9.0 ? 0.5 : 0.02);
    }
    EXPECT_EQ(starts, 1);
    EXPECT_TRUE(b.summary().inBar);
    int ends = 0;
    for (int i = 0; i < 10; ++i, t += dt) ends += b.update(t, false, false, 0, std::nan(""));
    EXPECT_EQ(ends, 1);
    const BarSummary s = b.summary();
    EXPECT_FALSE(s.inBar);
    EXPECT_EQ(s.barsCounted, 1);
    EXPECT_NEAR(s.meanMm, 190.0, 0.01);
    EXPECT_DOUBLE_EQ(s.minMm, 189.9);
    EXPECT_DOUBLE_EQ(s.maxMm, 190.1);
    EXPECT_NEAR(s.meanSigmaMm, 0.02, 1e-12);  // the body's alone
    // 300 pairs: the first 1 s after the start (2 pairs in: the start needs 3) and the last 1 s are out.
    EXPECT_GT(s.samples, 200);
    EXPECT_LT(s.samples, 245);
    // Next bar: statistics reset.
    for (int i = 0; i < 100; ++i, t += dt) b.update(t, true, true, 195.0, 0.03);
    EXPECT_EQ(b.summary().barsCounted, 2);
    EXPECT_DOUBLE_EQ(b.summary().minMm, 195.0);
    EXPECT_DOUBLE_EQ(b.summary().maxMm, 195.0);
    EXPECT_NEAR(b.summary().meanSigmaMm, 0.03, 1e-12);
}

TEST(BarStatistics, NoValueBeforeAnyCountedSample) {
    BarStatistics b(BarStatisticsOptions{});
    b.update(0, true, true, 190, 0.02);
    EXPECT_EQ(b.summary().samples, 0);
    EXPECT_TRUE(std::isnan(b.summary().meanMm));
    EXPECT_TRUE(std::isnan(b.summary().meanSigmaMm));
}

// Only valid diameters count: a pair not valid (refused by the engine or the sigma rule: its
// diameter and sigma are still numbers) changes neither the mean, the extremes nor the mean
// sigma; a valid one without an uncertainty counts for the diameter but not the sigma.
TEST(BarStatistics, OnlyValidDiametersCountAndTheirMeanSigma) {
    BarStatistics b(BarStatisticsOptions{1, 1, 0.0, 0.0});
    const std::int64_t dt = 33'333'333;
    std::int64_t t = 0;
    for (int i = 0; i < 30; ++i, t += dt) {
        const bool valid = i % 3 != 2;
        b.update(t, true, valid, valid ? 190.0 + 0.01 * (i % 3) : 250.0, valid ? 0.04 : 0.9);
    }
    b.update(t, true, true, 190.0, std::nan(""));
    const BarSummary s = b.summary();
    EXPECT_EQ(s.samples, 21);
    EXPECT_DOUBLE_EQ(s.minMm, 190.0);
    EXPECT_DOUBLE_EQ(s.maxMm, 190.01);
    EXPECT_NEAR(s.meanMm, (11 * 190.0 + 10 * 190.01) / 21, 1e-9);
    EXPECT_NEAR(s.meanSigmaMm, 0.04, 1e-12);
}

}  // namespace
}  // namespace hotgauge::pipeline
