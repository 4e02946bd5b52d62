// The measurement CSV (docs/formats.md): one row per measured pair, written the same way by
// `hotgauge measure` (a whole file) and by the daemon (appended as it measures).
#pragma once

#include <cstdint>
#include <string>

#include "core/measure/measure.h"

namespace hotgauge::io {

// The header line, with its newline.
[[nodiscard]] const std::string& measurementCsvHeader();
// One row, with its newline; values not valid are written as `nan`. leftUtcNs: the left frame's
// capture time on the wall clock (ns since 1970, UTC), 0 when unknown (a recording measured
// offline has no wall clock): `time_utc` is then empty.
[[nodiscard]] std::string measurementCsvRow(std::int64_t leftMonoNs, std::int64_t leftIndex,
                                            std::int64_t rightIndex, const measure::Measurement& m,
                                            std::int64_t leftUtcNs = 0);
// "2026-12-19T03:20:28.123Z" (ISO 8601, UTC, milliseconds); "" for 0 or less.
[[nodiscard]] std::string utcIsoMs(std::int64_t utcNs);

}  // namespace hotgauge::io
