// The register map as the PLC reads it (docs/registers.md): values, status bits, word orders,
// setpoint writes (accepted, refused, half floats, acknowledge) and their persistence.
#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <memory>
#include <mutex>
#include <sstream>
#include <thread>
#include <vector>

#include "io/log.h"
#include "io/modbus_words.h"
#include "pipeline/plc_interface.h"

namespace hotgauge::pipeline {
namespace {

PublishedMeasurement measured(std::uint64_t seq, double d, bool valid = true) {
    PublishedMeasurement p;
    p.sequence = seq;
    p.fromPair = true;
    p.m.barPresent = true;
    p.m.valid = valid;
    p.m.diameterMm = d;
    p.m.heightMm = 250.5;
    p.m.qr = -97.25;
    p.m.diameterSigmaMm = 0.0375;
    p.m.heightSigmaMm = 0.625;
    p.publishedMonoNs = static_cast<std::int64_t>(seq) * 33'000'000;
    p.cameraUp[0] = p.cameraUp[1] = true;
    return p;
}

std::vector<std::uint16_t> regs(const io::RegisterTable& t, std::uint16_t a, std::uint16_t n) {
    std::vector<std::uint16_t> v(n);
    EXPECT_TRUE(t.read(a, v));
    return v;
}

struct Fixture {
    explicit Fixture(io::WordOrder wordOrder = io::WordOrder::ABCD, AlarmOptions alarms = {1, 0.0, false},
                     PlcOptions o = {}, bool fromPlc = false) {
        o.wordOrder = wordOrder;
        o.alarms = alarms;
        o.persist = [this](const Setpoints& s) {
            if (!saveError.empty()) return saveError;
            persisted.push_back(s);
            return std::string();
        };
        Setpoints sp;
        sp.nominalMm = 190.0;
        sp.toleranceMinusMm = 1.0;
        sp.tolerancePlusMm = 1.0;
        sp.warningFraction = 0.8;
        plc = std::make_unique<PlcInterface>(table, o, sp, fromPlc);
        order = wordOrder;
    }
    float f(std::uint16_t a) const { return io::decodeFloat32(regs(table, a, 2).data(), order); }
    std::vector<std::uint16_t> floatWords(float v) const {
        std::uint16_t w[2];
        io::encodeFloat32(v, order, w);
        return {w[0], w[1]};
    }

    io::RegisterTable table{reg::kTableSize};
    io::WordOrder order;
    std::vector<Setpoints> persisted;
    std::string saveError;  // what persist answers; "" = saved
    std::unique_ptr<PlcInterface> plc;
};

std::vector<std::uint16_t> productWords(const Fixture& fx, float nominal) {
    std::vector<std::uint16_t> w;
    for (float v : {nominal, 0.5f, 0.5f, 0.6f}) {
        const auto x = fx.floatWords(v);
        w.insert(w.end(), x.begin(), x.end());
    }
    w.push_back(42);
    return w;
}

TEST(PlcInterface, MeasurementBlockCarriesTheValuesAndStatus) {
    for (io::WordOrder order :
         {io::WordOrder::ABCD, io::WordOrder::CDAB, io::WordOrder::BADC, io::WordOrder::DCBA}) {
        Fixture fx(order);
        EXPECT_TRUE(std::isnan(fx.f(reg::kDiameter)));  // nothing measured yet
        EXPECT_EQ(regs(fx.table, reg::kAgeMs, 2), std::vector<std::uint16_t>({0xFFFF, 0xFFFF}));
        fx.plc->publish(measured(7, 190.25));
        EXPECT_FLOAT_EQ(fx.f(reg::kDiameter), 190.25f);
        EXPECT_FLOAT_EQ(fx.f(reg::kHeight), 250.5f);
        EXPECT_FLOAT_EQ(fx.f(reg::kDeviation), 0.25f);
        EXPECT_FLOAT_EQ(fx.f(reg::kDiameterSigma), 0.0375f);
        EXPECT_FLOAT_EQ(fx.f(reg::kHeightSigma), 0.625f);
        const std::uint16_t st = regs(fx.table, reg::kStatus, 1)[0];
        EXPECT_EQ(st, kStatusValid | kStatusBarPresent | kStatusLeftOk | kStatusRightOk | kStatusCalibrated);
        EXPECT_EQ(regs(fx.table, reg::kSequence, 1)[0], 7);
        EXPECT_EQ(static_cast<std::int16_t>(regs(fx.table, reg::kQuality, 1)[0]), -973);  // Q_R x 10, rounded
        // As the pipeline publishes (before the planar branch): Q_R not known, register 9 says so.
        PublishedMeasurement early = measured(9, 190.25);
        early.m.qr = std::nan("");
        fx.plc->publish(early);
        EXPECT_EQ(regs(fx.table, reg::kQuality, 1)[0], kNoQuality);
        EXPECT_FLOAT_EQ(fx.f(reg::kDiameter), 190.25f);
        // Not valid: NaN, the valid bit clear, the sequence still counts. The uncertainties too,
        // though the engine gives one to a pair it refused for it.
        fx.plc->publish(measured(8, 0.0, false));
        EXPECT_TRUE(std::isnan(fx.f(reg::kDiameter)));
        EXPECT_TRUE(std::isnan(fx.f(reg::kDiameterSigma)));
        EXPECT_TRUE(std::isnan(fx.f(reg::kHeightSigma)));
        EXPECT_FALSE(regs(fx.table, reg::kStatus, 1)[0] & kStatusValid);
        EXPECT_EQ(regs(fx.table, reg::kSequence, 1)[0], 8);
    }
    // The ABCD words of a known value, as a PLC programmer checks them (123456.0 = 0x47F12000).
    Fixture fx;
    fx.plc->publish(measured(1, 123456.0));
    EXPECT_EQ(regs(fx.table, reg::kDiameter, 2), std::vector<std::uint16_t>({0x47F1, 0x2000}));
}

// Registers 0..23 are one measurement: a reader on another thread never sees the diameter of one
// publication beside the sequence or the uncertainties of another.
TEST(PlcInterface, TheWholeMeasurementBlockChangesInOneUpdate) {
    Fixture fx;
    std::atomic<bool> done{false};
    int torn = 0, seen = 0;
    std::thread reader([&] {
        while (!done.load() || seen == 0) {
            const std::vector<std::uint16_t> b = regs(fx.table, 0, reg::kMeasurementBlock);
            const std::uint16_t seq = b[reg::kSequence];
            if (seq == 0) continue;
            ++seen;
            const float d = io::decodeFloat32(&b[reg::kDiameter], fx.order);
            const float ds = io::decodeFloat32(&b[reg::kDiameterSigma], fx.order);
            const float hs = io::decodeFloat32(&b[reg::kHeightSigma], fx.order);
            if (d != static_cast<float>(190.0 + seq * 1e-3) || ds != static_cast<float>(seq * 1e-4) ||
                hs != static_cast<float>(seq * 1e-3))
                ++torn;
        }
    });
    for (std::uint64_t seq = 1; seq <= 3000; ++seq) {
        PublishedMeasurement p = measured(seq, 190.0 + static_cast<double>(seq) * 1e-3);
        p.m.diameterSigmaMm = static_cast<double>(seq) * 1e-4;
        p.m.heightSigmaMm = static_cast<double>(seq) * 1e-3;
        fx.plc->publish(p);
    }
    done = true;
    reader.join();
    EXPECT_GT(seen, 0);
    EXPECT_EQ(torn, 0) << "of " << seen << " reads";
    EXPECT_EQ(reg::kMeasurementBlock, 24);
}

// The sigma rule judges against the tolerance in force: the config's (1.0 mm each side: a quarter
// 0.25 mm) until the PLC writes its own (0.5 mm: 0.125 mm); off, or after a reload turns it off,
// it refuses nothing.
TEST(PlcInterface, TheSigmaRuleUsesTheToleranceInForce) {
    PlcOptions o;
    o.sigmaRule = true;
    Fixture fx(io::WordOrder::ABCD, {1, 0.0, false}, o);
    measure::Measurement m = measured(1, 190.0).m;
    m.diameterSigmaMm = 0.2;
    measure::Measurement a = m;
    EXPECT_FALSE(fx.plc->refuse(a));
    EXPECT_TRUE(a.valid);
    ASSERT_EQ(fx.table.write(reg::kNominal, productWords(fx, 190.0f)), 0);  // tolerance 0.5 mm each side
    measure::Measurement b = m;
    EXPECT_TRUE(fx.plc->refuse(b));
    EXPECT_FALSE(b.valid);
    EXPECT_EQ(b.invalidReason, "sigma 0.200 mm > a quarter of the tolerance (0.125 mm)");
    fx.plc->setRules({1, 0.0, false}, {}, false);
    measure::Measurement c = m;
    EXPECT_FALSE(fx.plc->refuse(c));
    EXPECT_TRUE(c.valid);
}

// A bar through the registers: its statistics (12-18) from the valid diameters only, and the log
// line at its end with the mean of their uncertainties.
TEST(PlcInterface, TheBarSummaryCountsValidDiametersAndLogsTheirMeanSigma) {
    std::ostringstream log;
    auto sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(log);
    io::moduleLogger("plc")->sinks().push_back(sink);
    PlcOptions o;
    o.bars = {1, 1, 0.0, 0.0};
    Fixture fx(io::WordOrder::ABCD, {1, 0.0, false}, o);
    std::uint64_t seq = 0;
    for (int i = 0; i < 12; ++i) {
        PublishedMeasurement p = measured(++seq, i % 4 == 3 ? 250.0 : 190.0 + 0.01 * (i % 4), i % 4 != 3);
        p.m.diameterSigmaMm = i % 4 == 3 ? 0.9 : 0.02 + 0.01 * (i % 4);  // a refused pair's still a number
        fx.plc->publish(p);
    }
    PublishedMeasurement gone = measured(++seq, 0.0, false);
    gone.m.barPresent = false;
    fx.plc->publish(gone);
    auto& sinks = io::moduleLogger("plc")->sinks();
    sinks.erase(std::remove(sinks.begin(), sinks.end(), sink), sinks.end());
    EXPECT_NEAR(fx.f(reg::kBarMean), 190.01f, 1e-4);
    EXPECT_FLOAT_EQ(fx.f(reg::kBarMin), 190.0f);
    EXPECT_FLOAT_EQ(fx.f(reg::kBarMax), 190.02f);
    EXPECT_EQ(fx.plc->bars().samples, 9);
    EXPECT_NEAR(fx.plc->bars().meanSigmaMm, 0.03, 1e-12);
    EXPECT_NE(log.str().find("bar 1 gone: mean 190.010 mm, mean σ 0.030 mm, min 190.000, max 190.020 (9 "
                             "diameters, head and tail excluded)"),
              std::string::npos)
        << log.str();
}

TEST(PlcInterface, SetpointWritesAreValidatedAppliedAndPersisted) {
    Fixture fx;
    EXPECT_FLOAT_EQ(fx.f(reg::kNominal), 190.0f);
    // A new product: nominal 150, tolerance 0.5/0.5, warning 0.6, id 42, in one FC 16 write.
    std::vector<std::uint16_t> w;
    for (float v : {150.0f, 0.5f, 0.5f, 0.6f}) {
        const auto x = fx.floatWords(v);
        w.insert(w.end(), x.begin(), x.end());
    }
    w.push_back(42);
    EXPECT_EQ(fx.table.write(reg::kNominal, w), 0);
    EXPECT_FLOAT_EQ(fx.f(reg::kNominal), 150.0f);
    EXPECT_EQ(regs(fx.table, reg::kProductId, 1)[0], 42);
    ASSERT_EQ(fx.persisted.size(), 1u);
    EXPECT_FLOAT_EQ(static_cast<float>(fx.persisted[0].nominalMm), 150.0f);
    EXPECT_EQ(fx.persisted[0].productId, 42);
    // Applied from the next measurement: 150.7 is over tolerance now.
    fx.plc->publish(measured(1, 150.7));
    EXPECT_TRUE(regs(fx.table, reg::kStatus, 1)[0] & kStatusOver);
    EXPECT_FLOAT_EQ(fx.f(reg::kDeviation), 0.7f);

    // Refused with exception 03 and not applied: a negative tolerance, half a float, a bad acknowledge.
    const auto neg = fx.floatWords(-1.0f);
    EXPECT_EQ(fx.table.write(reg::kTolMinus, neg), 3);
    EXPECT_FLOAT_EQ(fx.f(reg::kTolMinus), 0.5f);
    EXPECT_EQ(fx.table.write(reg::kNominal, std::vector<std::uint16_t>{0x4316}),
              3);  // FC 06 of a float's high word
    EXPECT_FLOAT_EQ(fx.f(reg::kNominal), 150.0f);
    EXPECT_EQ(fx.table.write(reg::kAcknowledge, std::vector<std::uint16_t>{2}), 3);
    EXPECT_EQ(fx.table.write(reg::kAcknowledge, std::vector<std::uint16_t>{0}), 3);  // only 1 acknowledges
    const auto negZero = fx.floatWords(-0.0f);
    EXPECT_EQ(fx.table.write(reg::kTolPlus, negZero), 3);
    EXPECT_EQ(fx.persisted.size(), 1u);
    // The measurement registers are not writable: exception 02 (the table's rule).
    EXPECT_EQ(fx.table.write(reg::kDiameter, std::vector<std::uint16_t>{0, 0}), 2);
}

TEST(PlcInterface, LatchedAlarmIsAcknowledgedThroughRegister109) {
    Fixture fx(io::WordOrder::ABCD, AlarmOptions{2, 0.0, true});
    fx.plc->publish(measured(1, 188.0));
    EXPECT_FALSE(regs(fx.table, reg::kStatus, 1)[0] & kStatusUnder);  // debounce: one is not enough
    fx.plc->publish(measured(2, 188.0));
    EXPECT_TRUE(regs(fx.table, reg::kStatus, 1)[0] & kStatusUnder);
    EXPECT_EQ(regs(fx.table, reg::kAlarmsCounted, 1)[0], 1);
    fx.plc->publish(measured(3, 190.0));
    fx.plc->publish(measured(4, 190.0));
    EXPECT_TRUE(regs(fx.table, reg::kStatus, 1)[0] & kStatusUnder);  // latched
    EXPECT_EQ(fx.table.write(reg::kAcknowledge, std::vector<std::uint16_t>{1}), 0);
    EXPECT_FALSE(regs(fx.table, reg::kStatus, 1)[0] & kStatusUnder);
    EXPECT_EQ(regs(fx.table, reg::kAcknowledge, 1)[0], 0);  // a command: reads back 0
    EXPECT_TRUE(fx.persisted.empty());                      // acknowledging changes no setpoint
}

TEST(PlcInterface, HeartbeatAdvancesWithoutMeasurementsAndAgeGrows) {
    Fixture fx;
    fx.plc->publish(measured(1, 190.0));
    const std::uint16_t h0 = regs(fx.table, reg::kHeartbeat, 1)[0];
    fx.plc->startHeartbeat();
    std::uint16_t h1 = h0;
    for (int i = 0; i < 100 && static_cast<std::uint16_t>(h1 - h0) < 3; ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
        h1 = regs(fx.table, reg::kHeartbeat, 1)[0];
    }
    fx.plc->stopHeartbeat();
    EXPECT_GE(static_cast<std::uint16_t>(h1 - h0), 3);
    // The measurement is 33 ms after the epoch of CLOCK_MONOTONIC's count: far in the past now.
    EXPECT_GT(io::decodeUint32(regs(fx.table, reg::kAgeMs, 2).data(), io::WordOrder::ABCD), 1000u);
    EXPECT_EQ(regs(fx.table, reg::kSequence, 1)[0], 1);  // the heartbeat rewrites the block, not the values
    EXPECT_FLOAT_EQ(fx.f(reg::kDiameter), 190.0f);
}

// Registers 80..86: what a PLC programmer checks on the first connection (docs/registers.md).
TEST(PlcInterface, IdentityAndTestPatternInEveryWordOrder) {
    for (io::WordOrder order :
         {io::WordOrder::ABCD, io::WordOrder::CDAB, io::WordOrder::BADC, io::WordOrder::DCBA}) {
        Fixture fx(order);
        EXPECT_EQ(regs(fx.table, reg::kMapVersion, 1)[0], kRegisterMapVersion);
        int major = -1, minor = -1, patch = -1;
        ASSERT_EQ(std::sscanf(HOTGAUGE_VERSION, "%d.%d.%d", &major, &minor, &patch), 3);
        EXPECT_EQ(
            regs(fx.table, reg::kSoftwareMajor, 3),
            std::vector<std::uint16_t>({static_cast<std::uint16_t>(major), static_cast<std::uint16_t>(minor),
                                        static_cast<std::uint16_t>(patch)}));
        EXPECT_EQ(fx.f(reg::kTestFloat), 123456.0f);
        EXPECT_EQ(regs(fx.table, reg::kTestWord, 1)[0], 0x1234);
    }
    // The words themselves, as the docs list them per order.
    const std::vector<std::pair<io::WordOrder, std::vector<std::uint16_t>>> words = {
        {io::WordOrder::ABCD, {0x47F1, 0x2000}},
        {io::WordOrder::CDAB, {0x2000, 0x47F1}},
        {io::WordOrder::BADC, {0xF147, 0x0020}},
        {io::WordOrder::DCBA, {0x0020, 0xF147}}};
    for (const auto& [order, w] : words) {
        Fixture fx(order);
        EXPECT_EQ(regs(fx.table, reg::kTestFloat, 2), w);
    }
}

TEST(PlcInterface, SimulatedInputAndUnkeptSetpointsShowInTheStatus) {
    PlcOptions o;
    o.simulatedInput = true;
    o.setpointsKept = false;
    Fixture fx(io::WordOrder::ABCD, {1, 0.0, false}, o);
    fx.plc->publish(measured(1, 190.0));
    const std::uint16_t st = regs(fx.table, reg::kStatus, 1)[0];
    EXPECT_TRUE(st & kStatusSimulated);
    EXPECT_TRUE(st & kStatusSetpointsNotKept);
    EXPECT_EQ(regs(fx.table, reg::kSetpointsKept, 1)[0], 0);
    Fixture live;
    live.plc->publish(measured(1, 190.0));
    EXPECT_FALSE(regs(live.table, reg::kStatus, 1)[0] & (kStatusSimulated | kStatusSetpointsNotKept));
    EXPECT_EQ(regs(live.table, reg::kSetpointsKept, 1)[0], 1);
}

// A save that fails is not acknowledged: exception 04, nothing applied, counted in 64-65.
TEST(PlcInterface, SetpointsThatCannotBeKeptAreRefusedWithException04) {
    Fixture fx;
    fx.saveError = "cannot create /state/setpoints.yaml.tmp.1: Read-only file system";
    EXPECT_EQ(fx.table.write(reg::kNominal, productWords(fx, 150.0f)), 4);
    EXPECT_FLOAT_EQ(fx.f(reg::kNominal), 190.0f);
    EXPECT_EQ(fx.plc->setpoints().nominalMm, 190.0);
    EXPECT_FALSE(fx.plc->plcSetpointsInForce());
    fx.plc->health(PipelineStats{});
    EXPECT_EQ(io::decodeUint32(regs(fx.table, reg::kSetpointSavesFailed, 2).data(), io::WordOrder::ABCD), 1u);
    fx.saveError.clear();
    EXPECT_EQ(fx.table.write(reg::kNominal, productWords(fx, 150.0f)), 0);
    EXPECT_FLOAT_EQ(fx.f(reg::kNominal), 150.0f);
}

// The config's tolerance.* are defaults: a reload applies them until the PLC writes its own.
TEST(PlcInterface, ReloadedDefaultsApplyOnlyUntilThePlcWrites) {
    Fixture fx;
    Setpoints d = fx.plc->setpoints();
    d.nominalMm = 200.0;
    EXPECT_EQ(fx.plc->setDefaults(d), DefaultsOutcome::Applied);
    EXPECT_FLOAT_EQ(fx.f(reg::kNominal), 200.0f);
    EXPECT_EQ(fx.plc->setDefaults(d), DefaultsOutcome::Unchanged);
    ASSERT_EQ(fx.table.write(reg::kNominal, productWords(fx, 150.0f)), 0);
    d.nominalMm = 210.0;
    EXPECT_EQ(fx.plc->setDefaults(d), DefaultsOutcome::PlcSetpointsInForce);
    EXPECT_FLOAT_EQ(fx.f(reg::kNominal), 150.0f);
    // Setpoints kept from the last run are the PLC's as well.
    Fixture kept(io::WordOrder::ABCD, {1, 0.0, false}, {}, true);
    EXPECT_EQ(kept.plc->setDefaults(d), DefaultsOutcome::PlcSetpointsInForce);
    EXPECT_FLOAT_EQ(kept.f(reg::kNominal), 190.0f);
}

TEST(PlcInterface, SecondHealthBlockCarriesTheServiceFigures) {
    Fixture fx;
    PipelineStats s;
    s.camera[0].errorFrames = 3;
    s.camera[1].errorFrames = 70000;
    ServiceHealth h;
    h.csvRowsNotWritten = 12;
    h.refusedWrongUnit = 5;
    h.refusedBadAddress = 6;
    h.refusedBadFunction = 7;
    h.refusedBadQuantity = 8;
    fx.plc->health(s, h);
    auto u32 = [&](std::uint16_t a) {
        return io::decodeUint32(regs(fx.table, a, 2).data(), io::WordOrder::ABCD);
    };
    EXPECT_EQ(u32(reg::kCsvRowsNotWritten), 12u);
    EXPECT_EQ(u32(reg::kLeftErrorFrames), 3u);
    EXPECT_EQ(u32(reg::kRightErrorFrames), 70000u);
    EXPECT_EQ(u32(reg::kRefusedWrongUnit), 5u);
    EXPECT_EQ(u32(reg::kRefusedBadAddress), 6u);
    EXPECT_EQ(u32(reg::kRefusedBadFunction), 7u);
    EXPECT_EQ(u32(reg::kRefusedBadQuantity), 8u);
}

// Item 14: saves run on the saver thread; the write's answer waits for its save, writes arriving
// during a save are saved once together (the latest wins) and each is answered.
TEST(PlcInterface, SetpointSavesAreAnsweredWhenOnDiskAndCoalesced) {
    std::mutex m;
    std::condition_variable cv;
    bool release = false, entered = false;
    std::vector<float> saved;
    std::string failWith;
    PlcOptions o;
    o.persist = [&](const Setpoints& s) {
        std::unique_lock<std::mutex> lock(m);
        entered = true;
        cv.notify_all();
        cv.wait(lock, [&] { return release; });
        saved.push_back(static_cast<float>(s.nominalMm));
        return failWith;
    };
    io::RegisterTable table{reg::kTableSize};
    PlcInterface plc(table, o, Setpoints{});
    auto words = [](float v) {
        std::vector<std::uint16_t> w(2);
        io::encodeFloat32(v, io::WordOrder::ABCD, w.data());
        return w;
    };
    std::vector<int> answers;
    auto done = [&](std::uint8_t code) {
        std::lock_guard<std::mutex> lock(m);
        answers.push_back(code);
        cv.notify_all();
    };
    auto nominal = [&] {
        return io::decodeFloat32(regs(table, reg::kNominal, 2).data(), io::WordOrder::ABCD);
    };
    EXPECT_EQ(table.write(reg::kNominal, words(150.0f), done), io::RegisterTable::kDeferred);
    // The first save is under way (blocked); more writes queue behind it.
    {
        std::unique_lock<std::mutex> lock(m);
        ASSERT_TRUE(cv.wait_for(lock, std::chrono::seconds(20), [&] { return entered; }));
    }
    EXPECT_EQ(table.write(reg::kNominal, words(151.0f), done), io::RegisterTable::kDeferred);
    // A write of another setpoint merges with the pending nominal, not the registers in force.
    const auto tol = words(0.25f);
    std::vector<std::uint16_t> w3 = words(152.0f);
    w3.insert(w3.end(), tol.begin(), tol.end());
    EXPECT_EQ(table.write(reg::kNominal, w3, done), io::RegisterTable::kDeferred);
    EXPECT_EQ(table.write(reg::kTolPlus, words(0.5f), done), io::RegisterTable::kDeferred);
    EXPECT_FLOAT_EQ(nominal(), 190.0f);  // nothing applied before it is on disk
    {
        std::unique_lock<std::mutex> lock(m);
        release = true;
        cv.notify_all();
        ASSERT_TRUE(cv.wait_for(lock, std::chrono::seconds(20), [&] { return answers.size() == 4; }));
    }
    EXPECT_EQ(answers, std::vector<int>({0, 0, 0, 0}));
    // One save for the first, one for the three that waited together (the latest of them).
    ASSERT_EQ(saved.size(), 2u);
    EXPECT_FLOAT_EQ(saved[0], 150.0f);
    EXPECT_FLOAT_EQ(saved[1], 152.0f);
    EXPECT_FLOAT_EQ(nominal(), 152.0f);
    EXPECT_FLOAT_EQ(static_cast<float>(plc.setpoints().toleranceMinusMm), 0.25f);
    EXPECT_FLOAT_EQ(static_cast<float>(plc.setpoints().tolerancePlusMm), 0.5f);
    // A failed save: every write it carried is refused with 04, nothing applied.
    {
        std::lock_guard<std::mutex> lock(m);
        failWith = "disk full";
        answers.clear();
    }
    EXPECT_EQ(table.write(reg::kNominal, words(160.0f)), 4);  // the waiting form, as a test or tool uses it
    EXPECT_FLOAT_EQ(nominal(), 152.0f);
}

TEST(MaxGapWindow, LongestGapOfTheLastMinute) {
    MaxGapWindow w(60'000'000'000LL);
    const std::int64_t ms = 1'000'000;
    std::int64_t t = 0;
    w.tick(t);
    EXPECT_EQ(w.maxGapNs(), 0);
    for (int i = 0; i < 10; ++i) w.tick(t += 100 * ms);
    EXPECT_EQ(w.maxGapNs(), 100 * ms);
    w.tick(t += 8000 * ms);  // a stall of 8 s
    for (int i = 0; i < 100; ++i) w.tick(t += 100 * ms);
    EXPECT_EQ(w.maxGapNs(), 8000 * ms);
    w.tick(t += 300 * ms);
    EXPECT_EQ(w.maxGapNs(), 8000 * ms);
    // A minute after the stall's end only the later gaps count.
    for (int i = 0; i < 600; ++i) w.tick(t += 100 * ms);
    EXPECT_EQ(w.maxGapNs(), 300 * ms);
    for (int i = 0; i < 600; ++i) w.tick(t += 100 * ms);
    EXPECT_EQ(w.maxGapNs(), 100 * ms);
}

}  // namespace
}  // namespace hotgauge::pipeline
