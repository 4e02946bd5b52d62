// The calibration file (docs/calibration.md): a versioned, self-describing YAML document.
// Writing gives text (the caller stores it with io::writeFileAtomically); reading validates
// every field and gives either a complete calibration or an error, never a part of one.
#pragma once

#include <memory>
#include <string>

#include "core/calibration.h"

namespace hotgauge::config {

inline constexpr const char* kCalibrationFormat = "hotgauge-calibration";
inline constexpr int kCalibrationVersion = 1;

// The calibration as YAML, commented, every number written so that it reads back exactly.
[[nodiscard]] std::string renderCalibrationYaml(const calib::StationCalibration& calibration);

// Exactly one of the two is set. The error reads "FILE:LINE:COLUMN: key.path: reason".
struct CalibrationResult {
    std::shared_ptr<const calib::StationCalibration> calibration;
    std::string error;

    [[nodiscard]] bool ok() const { return calibration != nullptr; }
};

// Reads and validates a calibration file. Never throws.
[[nodiscard]] CalibrationResult loadCalibrationFile(const std::string& path);
// As loadCalibrationFile for text in memory; `name` stands for the file in messages.
[[nodiscard]] CalibrationResult loadCalibrationString(const std::string& text, const std::string& name);

}  // namespace hotgauge::config
