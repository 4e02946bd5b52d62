// The setpoints' check.
#include "core/setpoints.h"

#include <cmath>

namespace hotgauge {

std::string checkSetpoints(const Setpoints& s) {
    // -0.0 compares equal to 0 but is not a tolerance anyone means (and prints as "-0.000").
    auto usable = [](double v) { return std::isfinite(v) && !std::signbit(v); };
    if (!usable(s.nominalMm) || s.nominalMm <= 0 || s.nominalMm > 5000)
        return "the nominal diameter must be above 0 and at most 5000 mm";
    if (!usable(s.toleranceMinusMm) || s.toleranceMinusMm < 0 || s.toleranceMinusMm >= s.nominalMm)
        return "the minus tolerance must be at least 0 mm (not -0) and below the nominal diameter";
    if (!usable(s.tolerancePlusMm) || s.tolerancePlusMm < 0 || s.tolerancePlusMm > 1000)
        return "the plus tolerance must be from 0 (not -0) to 1000 mm";
    if (!usable(s.warningFraction) || s.warningFraction < 0 || s.warningFraction > 1)
        return "the warning fraction must be from 0 (not -0) to 1 (of the tolerance)";
    if (s.productId < 0 || s.productId > 65535) return "the product id must be from 0 to 65535";
    return {};
}

}  // namespace hotgauge
