// Which of the two cameras: the left one is the reference the right is registered onto.
#pragma once

namespace hotgauge {

enum class Side { Left = 0, Right = 1 };
[[nodiscard]] constexpr const char* sideName(Side s) { return s == Side::Left ? "left" : "right"; }
[[nodiscard]] constexpr int sideIndex(Side s) { return static_cast<int>(s); }

}  // namespace hotgauge
