// Timestamp pairing: nearest frames within tolerance, drops, offsets, drift; streaming equals
// an exhaustive reference.
#include <gtest/gtest.h>

#include <cstdlib>
#include <random>

#include "core/measure/pairing.h"

namespace hotgauge::measure {
namespace {

std::vector<StampRef> stamps(int n, std::int64_t startNs, double periodNs, double dropP, double jitterNs,
                             unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    std::normal_distribution<double> g(0, 1);
    std::vector<StampRef> out;
    for (int i = 0; i < n; ++i) {
        if (u(rng) < dropP) continue;
        out.push_back({startNs + static_cast<std::int64_t>(i * periodNs + jitterNs * g(rng)), i,
                       static_cast<std::int64_t>(out.size())});
    }
    return out;
}

// Reference: a left frame pairs with right frame r when r is its nearest right frame within
// the tolerance and it is r's nearest left frame (mutual nearest neighbours).
std::vector<FramePair> reference(const std::vector<StampRef>& L, const std::vector<StampRef>& R,
                                 std::int64_t tol) {
    auto nearest = [](const std::vector<StampRef>& v, std::int64_t t) {
        size_t best = 0;
        for (size_t k = 1; k < v.size(); ++k)
            if (std::llabs(v[k].monoNs - t) < std::llabs(v[best].monoNs - t)) best = k;
        return best;
    };
    std::vector<FramePair> out;
    for (size_t i = 0; i < L.size(); ++i) {
        const size_t j = nearest(R, L[i].monoNs);
        if (std::llabs(R[j].monoNs - L[i].monoNs) > tol) continue;
        if (nearest(L, R[j].monoNs) != i) continue;
        out.push_back({L[i], R[j]});
    }
    return out;
}

TEST(Pairing, OffsetAndDriftWithinHalfAPeriod) {
    const double period = 33'333'333.0;
    const auto L = stamps(300, 1'000'000'000, period, 0.0, 50'000, 1);
    const auto R = stamps(300, 1'004'000'000, period * (1 + 50e-6), 0.0, 50'000, 2);
    std::int64_t ul = -1, ur = -1;
    const auto pairs = pairAll(L, R, halfMedianIntervalNs(L), &ul, &ur);
    ASSERT_EQ(pairs.size(), 300u);
    EXPECT_EQ(ul, 0);
    EXPECT_EQ(ur, 0);
    for (const FramePair& p : pairs) {
        EXPECT_EQ(p.left.index, p.right.index);
        EXPECT_LT(std::llabs(p.skewNs()), 5'000'000);
    }
}

TEST(Pairing, DropsAreCountedAndNeverMispaired) {
    const double period = 33'333'333.0;
    const auto L = stamps(500, 1'000'000'000, period, 0.05, 100'000, 3);
    const auto R = stamps(500, 1'003'000'000, period, 0.05, 100'000, 4);
    std::int64_t ul = 0, ur = 0;
    const std::int64_t tol = static_cast<std::int64_t>(period / 2);
    const auto pairs = pairAll(L, R, tol, &ul, &ur);
    const auto ref = reference(L, R, tol);
    ASSERT_EQ(pairs.size(), ref.size());
    for (size_t k = 0; k < pairs.size(); ++k) {
        EXPECT_EQ(pairs[k].left.index, ref[k].left.index);
        EXPECT_EQ(pairs[k].right.index, ref[k].right.index);
        EXPECT_EQ(pairs[k].left.index, pairs[k].right.index);  // offset 3 ms: same exposure slot
    }
    EXPECT_EQ(static_cast<std::int64_t>(L.size()), static_cast<std::int64_t>(pairs.size()) + ul);
    EXPECT_EQ(static_cast<std::int64_t>(R.size()), static_cast<std::int64_t>(pairs.size()) + ur);
    EXPECT_GT(ul, 10);
}

TEST(Pairing, RandomStreamsKeepEveryMutualNearestPairAndNothingOutOfTolerance) {
    for (unsigned seed = 10; seed < 30; ++seed) {
        std::mt19937 rng(seed);
        const double pl = 20e6 + 20e6 * std::uniform_real_distribution<double>(0, 1)(rng);
        const double pr = pl * (1 + std::uniform_real_distribution<double>(-0.05, 0.05)(rng));
        const auto L = stamps(200, 0, pl, 0.1, 2e6, seed);
        const auto R = stamps(200, 7'000'000, pr, 0.1, 2e6, seed + 100);
        const std::int64_t tol = static_cast<std::int64_t>(pl / 2);
        std::int64_t ul = 0, ur = 0;
        const auto pairs = pairAll(L, R, tol, &ul, &ur);
        // Every frame used once, in order, within tolerance, and the counts add up.
        for (size_t k = 0; k < pairs.size(); ++k) {
            EXPECT_LE(std::llabs(pairs[k].skewNs()), tol);
            if (k) {
                EXPECT_GT(pairs[k].left.position, pairs[k - 1].left.position);
                EXPECT_GT(pairs[k].right.position, pairs[k - 1].right.position);
            }
        }
        EXPECT_EQ(static_cast<std::int64_t>(L.size()), static_cast<std::int64_t>(pairs.size()) + ul);
        EXPECT_EQ(static_cast<std::int64_t>(R.size()), static_cast<std::int64_t>(pairs.size()) + ur);
        // Frames that are each other's nearest are always paired; the streaming pairer may also
        // pair a frame with its second-nearest partner when the nearest went to a closer frame.
        const auto ref = reference(L, R, tol);
        size_t k = 0;
        for (const FramePair& want : ref) {
            while (k < pairs.size() && pairs[k].left.position < want.left.position) ++k;
            ASSERT_LT(k, pairs.size()) << "seed " << seed;
            EXPECT_EQ(pairs[k].left.position, want.left.position) << "seed " << seed;
            EXPECT_EQ(pairs[k].right.position, want.right.position) << "seed " << seed;
        }
        EXPECT_GE(pairs.size(), ref.size());
    }
}

// The daemon's pairer knows frames come at least half a period apart: it decides without waiting
// for the next frame whenever that frame could not be nearer, and decides the same pairs.
TEST(Pairing, KnownLeastIntervalDecidesEarlierAndTheSame) {
    for (unsigned seed = 40; seed < 60; ++seed) {
        const double period = 33'333'333.0;
        std::mt19937 rng(seed);
        const double offset = std::uniform_real_distribution<double>(-12e6, 12e6)(rng);
        const auto L = stamps(300, 1'000'000'000, period, 0.05, 100'000, seed);
        const auto R = stamps(300, static_cast<std::int64_t>(1'000'000'000 + offset), period * (1 + 5e-5),
                              0.05, 100'000, seed + 1000);
        const std::int64_t tol = static_cast<std::int64_t>(period / 2);
        const auto ref = pairAll(L, R, tol);
        Pairer p(tol, static_cast<std::int64_t>(period / 2));
        std::vector<FramePair> got;
        size_t i = 0, j = 0, early = 0;
        while (i < L.size() || j < R.size()) {
            if (j >= R.size() || (i < L.size() && L[i].monoNs <= R[j].monoNs))
                p.pushLeft(L[i++]);
            else
                p.pushRight(R[j++]);
            while (auto fp = p.next()) {
                // Decided while the frame just pushed is one of the pair: nothing after it was needed.
                early += (fp->left.position == static_cast<std::int64_t>(i) - 1 ||
                          fp->right.position == static_cast<std::int64_t>(j) - 1);
                got.push_back(*fp);
            }
        }
        while (auto fp = p.next(true)) got.push_back(*fp);
        ASSERT_EQ(got.size(), ref.size()) << "seed " << seed;
        for (size_t k = 0; k < got.size(); ++k) {
            EXPECT_EQ(got[k].left.position, ref[k].left.position) << "seed " << seed;
            EXPECT_EQ(got[k].right.position, ref[k].right.position) << "seed " << seed;
        }
        // With |offset| below a quarter period most pairs are decided as their second frame arrives.
        if (std::abs(offset) < period / 4) {
            EXPECT_GT(early, got.size() * 8 / 10) << "seed " << seed;
        }
    }
}

TEST(Pairing, WaitsForLookAheadUntilFlushed) {
    Pairer p(10);
    p.pushLeft({100, 0, 0});
    p.pushRight({95, 0, 0});  // before the left frame: a later right one could be nearer
    EXPECT_FALSE(p.next().has_value());
    p.pushRight({99, 1, 1});
    EXPECT_FALSE(p.next().has_value());  // 95 is out (99 is nearer); 99 waits for the next one
    p.pushRight({104, 2, 2});
    const auto fp = p.next();
    ASSERT_TRUE(fp.has_value());
    EXPECT_EQ(fp->right.index, 1);
    EXPECT_EQ(p.unpairedRight(), 1);
    p.pushLeft({200, 1, 1});
    EXPECT_FALSE(p.next(true).has_value());  // 104 is too far from 200: both unpaired
    EXPECT_EQ(p.unpairedLeft(), 1);
    EXPECT_EQ(p.unpairedRight(), 2);
}

// A camera whose frames pile up while the other lags (its queue grows past its first buffer
// while the front has moved on, so the buffer is wrapped), then all of them pair in order.
TEST(Pairing, FramesPiledUpAcrossTheQueuesGrowthPairInOrder) {
    Pairer p(10);
    std::int64_t t = 0, pairs = 0;
    const auto pairAllNow = [&] {
        while (auto fp = p.next(true)) {
            EXPECT_EQ(fp->left.index, fp->right.index);
            EXPECT_EQ(fp->left.index, pairs);
            ++pairs;
        }
    };
    for (int round = 0; round < 5; ++round) {
        const int n = 11 + 23 * round;  // 11, 34, 57, ...: each round deeper than the last
        for (int i = 0; i < n; ++i) p.pushRight({t + 100 * i + 3, pairs + i, 0});
        EXPECT_EQ(p.pendingRight(), static_cast<size_t>(n));
        for (int i = 0; i < n; ++i) p.pushLeft({t + 100 * i, pairs + i, 0});
        pairAllNow();
        EXPECT_EQ(p.pendingLeft() + p.pendingRight(), 0u);
        t += 100 * n;
    }
    EXPECT_EQ(pairs, 11 + 34 + 57 + 80 + 103);
    EXPECT_EQ(p.unpairedLeft() + p.unpairedRight(), 0);
}

// A silent right camera: the left frames do not pile up beyond the maximum wait, and every frame
// dropped is reported once, so the daemon can give its buffer back.
TEST(Pairing, ExpireBoundsTheWaitAndReportsEveryDroppedFrame) {
    Pairer p(10);
    std::vector<std::int64_t> dropped[2];
    p.onUnpaired([&](int side, const StampRef& s) { dropped[side].push_back(s.position); });
    for (std::int64_t i = 0; i < 20; ++i) {
        p.pushLeft({i * 33, i, i});
        p.expire(100);
        EXPECT_FALSE(p.next().has_value());
        EXPECT_LE(p.pendingLeft(), 4u);  // 100 ns at 33 ns per frame: the newest and 3 before it
    }
    EXPECT_EQ(p.unpairedLeft(), 16);
    ASSERT_EQ(dropped[0].size(), 16u);
    for (size_t k = 0; k < dropped[0].size(); ++k) EXPECT_EQ(dropped[0][k], static_cast<std::int64_t>(k));
    // The right camera returns: the newest left frame pairs, the rest are reported unpaired.
    p.pushRight({19 * 33 + 2, 0, 100});
    p.pushLeft({20 * 33, 20, 20});
    const auto fp = p.next();
    ASSERT_TRUE(fp.has_value());
    EXPECT_EQ(fp->left.position, 19);
    EXPECT_EQ(fp->right.position, 100);
    EXPECT_FALSE(p.next(true).has_value());
    EXPECT_EQ(dropped[0].size() + 1, 21u);  // 0..18 dropped, 19 paired, 20 flushed
    EXPECT_EQ(static_cast<std::int64_t>(dropped[0].size()), p.unpairedLeft());
    EXPECT_TRUE(dropped[1].empty());
}

// A camera whose recording has ended: a pair waiting for its look-ahead is decided, the other
// camera's later frames are unpaired at once (they cannot wait for a partner: a replay that does
// not expire frames would hold their buffers for ever), and the running camera's own look-ahead
// is still awaited, so the pairs are those of pairAll.
TEST(Pairing, AnEndedCameraDecidesItsLookAheadAndReleasesTheOthersFrames) {
    Pairer p(10);
    p.pushLeft({100, 0, 0});
    p.pushRight({95, 0, 0});
    EXPECT_FALSE(p.next().has_value());  // a later right frame could be nearer
    p.markEnded(1);
    const auto fp = p.next();
    ASSERT_TRUE(fp.has_value());
    EXPECT_EQ(fp->right.index, 0);
    p.pushLeft({133, 1, 1});
    EXPECT_FALSE(p.next().has_value());
    EXPECT_EQ(p.pendingLeft(), 0u);
    EXPECT_EQ(p.unpairedLeft(), 1);

    Pairer q(10);
    q.pushRight({100, 0, 0});
    q.markEnded(1);
    q.pushLeft({95, 0, 0});
    EXPECT_FALSE(q.next().has_value());  // the left camera goes on: 95 waits for its look-ahead
    q.pushLeft({99, 1, 1});
    EXPECT_FALSE(q.next().has_value());  // 95 is out (99 is nearer), 99 waits in turn
    q.pushLeft({104, 2, 2});
    const auto fq = q.next();
    ASSERT_TRUE(fq.has_value());
    EXPECT_EQ(fq->left.index, 1);
    EXPECT_FALSE(q.next().has_value());
    EXPECT_EQ(q.pendingLeft(), 0u);  // 104: no right frame can come
    EXPECT_EQ(q.unpairedLeft(), 2);
    const auto all = pairAll({{95, 0, 0}, {99, 1, 1}, {104, 2, 2}}, {{100, 0, 0}}, 10);
    ASSERT_EQ(all.size(), 1u);
    EXPECT_EQ(all[0].left.index, fq->left.index);
}

}  // namespace
}  // namespace hotgauge::measure
