// Subpixel peaks of an edge-strength map along a profile.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/measure/edge_map.h"

namespace hotgauge::measure {
namespace {

TEST(EdgeMapPeak, RecoversTheCentreOfASampledParabolaAndGaussian) {
    for (double c : {10.0, 10.25, 10.5, 10.9}) {
        std::vector<float> g(24);
        for (size_t i = 0; i < g.size(); ++i)
            g[i] = static_cast<float>(std::exp(-0.5 * std::pow((i - c) / 1.2, 2)));
        const auto p = edgeMapPeak(g, 100.0, 100.0 + c + 0.7, 4.0);
        ASSERT_TRUE(p.has_value());
        EXPECT_NEAR(*p, 100.0 + c, 0.05) << c;  // a parabola on a Gaussian: a small, bounded bias
    }
}

TEST(EdgeMapPeak, NoInteriorMaximumOrFlatMapGivesNothing) {
    std::vector<float> ramp(16);
    for (size_t i = 0; i < ramp.size(); ++i) ramp[i] = static_cast<float>(i);
    EXPECT_FALSE(edgeMapPeak(ramp, 0, 8, 3).has_value());
    std::vector<float> flat(16, 1.0f);
    EXPECT_FALSE(edgeMapPeak(flat, 0, 8, 3).has_value());
}

}  // namespace
}  // namespace hotgauge::measure
