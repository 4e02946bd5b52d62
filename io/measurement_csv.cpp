// Rows of the measurement CSV.
#include "io/measurement_csv.h"

#include <cmath>
#include <cstdio>
#include <ctime>

namespace hotgauge::io {
namespace {

std::string fmtOrNan(bool ok, double v, const char* f) {
    if (!ok || !std::isfinite(v)) return "nan";
    char buf[64];
    std::snprintf(buf, sizeof buf, f, v);
    return buf;
}

}  // namespace

std::string utcIsoMs(std::int64_t utcNs) {
    if (utcNs <= 0) return {};
    const std::time_t s = static_cast<std::time_t>(utcNs / 1'000'000'000);
    std::tm tm{};
    ::gmtime_r(&s, &tm);
    char buf[96];
    std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900, tm.tm_mon + 1,
                  tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, static_cast<int>(utcNs / 1'000'000 % 1000));
    return buf;
}

const std::string& measurementCsvHeader() {
    static const std::string h =
        "timestamp_ns,left_index,right_index,diameter_mm,diameter_planar_mm,height_mm,qr,profiles,spread_mm,"
        "valid,time_utc,diameter_sigma_mm,height_sigma_mm\n";
    return h;
}

std::string measurementCsvRow(std::int64_t leftMonoNs, std::int64_t leftIndex, std::int64_t rightIndex,
                              const measure::Measurement& m, std::int64_t leftUtcNs) {
    char row[512];
    std::snprintf(row, sizeof row, "%lld,%lld,%lld,%s,%s,%s,%.2f,%d,%s,%d,%s,%s,%s\n",
                  static_cast<long long>(leftMonoNs), static_cast<long long>(leftIndex),
                  static_cast<long long>(rightIndex), fmtOrNan(m.valid, m.diameterMm, "%.4f").c_str(),
                  fmtOrNan(m.valid, m.diameterPlanarMm, "%.4f").c_str(),
                  fmtOrNan(m.valid, m.heightMm, "%.3f").c_str(), m.qr, m.profiles,
                  fmtOrNan(m.valid, m.spreadMm, "%.4f").c_str(), m.valid ? 1 : 0, utcIsoMs(leftUtcNs).c_str(),
                  fmtOrNan(m.valid, m.diameterSigmaMm, "%.4f").c_str(),
                  fmtOrNan(m.valid, m.heightSigmaMm, "%.4f").c_str());
    return row;
}

}  // namespace hotgauge::io
