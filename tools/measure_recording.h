// Measuring a whole recording offline: pairing, the engine on every pair, the CSV, a summary.
// Shared by `hotgauge measure` and `hotgauge demo`.
#pragma once

#include <cstdint>
#include <cstdio>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/measure/measure.h"
#include "io/recording.h"

namespace hotgauge::tools {

struct RecordingSummary {
    std::int64_t pairs = 0, valid = 0, withBar = 0;
    std::int64_t unpairedLeft = 0, unpairedRight = 0;
    double meanMm = 0, minMm = 0, maxMm = 0;
    // Against truth.csv when the recording has one (valid pairs with a bar present).
    std::int64_t compared = 0;
    double rmsErrorMm = 0, maxErrorMm = 0, rmsPlanarErrorMm = 0, maxHeightErrorMm = 0;
    std::int64_t validWithoutBar = 0, barWithoutValid = 0;
    std::map<std::string, std::int64_t> invalidReasons;  // why pairs were not valid, counted
};

struct PairReport {
    std::int64_t leftIndex = 0, rightIndex = 0, skewNs = 0;
    const measure::Measurement* measurement = nullptr;
    const io::TruthRow* truth = nullptr;  // null when the recording has no truth for the frame
};

struct RecordingRunOptions {
    std::int64_t toleranceNs = 0;                   // 0 = half the left camera's median frame interval
    std::int64_t maxPairs = 0;                      // 0 = all
    bool progress = true;                           // a progress line on stderr
    std::function<void(const PairReport&)> onPair;  // called after every pair (may be empty)
};

// Measures every pair; writes the CSV (exact header, see docs/formats.md) atomically to csvPath
// when it is not empty. Returns nothing or an error naming the frame or file that failed: Data for
// the recording (a broken frame stops the run: offline there is nothing to soldier on for, the
// recording is wrong), CantCreate for the CSV.
[[nodiscard]] std::optional<Error> measureRecording(const measure::MeasurementEngine& engine,
                                                    io::RecordingReader& reader,
                                                    const RecordingRunOptions& options,
                                                    const std::string& csvPath, RecordingSummary& summary);

void printSummary(std::FILE* out, const RecordingSummary& s);

}  // namespace hotgauge::tools
