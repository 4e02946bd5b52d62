// The CSV sink.
#include "pipeline/sinks.h"

#include "io/measurement_csv.h"

namespace hotgauge::pipeline {

std::string CsvFileSink::open(const std::string& path, const io::CsvAppenderOptions& options) {
    return file_.open(path, io::measurementCsvHeader(), options);
}

void CsvFileSink::publish(const PublishedMeasurement& p) {
    if (!p.fromPair) return;
    // Not written is counted and logged by the appender; the measurement goes on (the registers
    // matter more than the file).
    (void)file_.append(io::measurementCsvRow(p.leftMonoNs, p.leftIndex, p.rightIndex, p.m, p.leftUtcNs));
}

}  // namespace hotgauge::pipeline
