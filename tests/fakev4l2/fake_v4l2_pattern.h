// The fake V4L2 device's test pattern, shared by the shim that paints it and the tests that check it.
//
// Each pixel depends on its column, its row and the frame's 32-bit V4L2 sequence number, so a test
// can tell which frame arrived, whether rows were taken with the right stride (bytesperline) and
// whether 16-bit samples kept their byte order. The 8-bit ramp is smooth (slope 1 across, 2 down)
// so JPEG keeps it within a few grey levels, while frames one sequence apart differ by 37 levels.
#pragma once

#include <cstdint>

namespace hotgauge::fakev4l2 {

[[nodiscard]] constexpr std::uint8_t pattern8(int x, int y, std::uint32_t sequence) {
    return static_cast<std::uint8_t>(
        (static_cast<std::uint32_t>(x) + 2u * static_cast<std::uint32_t>(y) + 37u * sequence) & 0xFFu);
}

// Both bytes vary from pixel to pixel, so a byte-swapped or truncated sample cannot pass.
[[nodiscard]] constexpr std::uint16_t pattern16(int x, int y, std::uint32_t sequence) {
    return static_cast<std::uint16_t>(
        (static_cast<std::uint32_t>(x) * 97u + static_cast<std::uint32_t>(y) * 301u + sequence * 1009u) &
        0xFFFFu);
}

// YUYV chroma bytes: anything but the luma, so a converter that takes the wrong bytes is caught.
[[nodiscard]] constexpr std::uint8_t patternChroma(int x, int y, std::uint32_t sequence) {
    return static_cast<std::uint8_t>(255u - pattern8(x, y, sequence) / 2u);
}

}  // namespace hotgauge::fakev4l2
