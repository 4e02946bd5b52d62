// Measurement sinks that need no network: the latest publication (for the status line, the log
// summary and, later, the registers), every publication kept in memory (tests, benches), and the
// measurement CSV appended as the daemon measures.
#pragma once

#include <mutex>
#include <string>
#include <vector>

#include "io/csv_appender.h"
#include "pipeline/pipeline.h"

namespace hotgauge::pipeline {

// What the PLC sees (observed timing). Thread-safe: publish() from the publish thread, latest()
// from anywhere.
class LatestMeasurement final : public MeasurementSink {
  public:
    [[nodiscard]] SinkTiming timing() const override { return SinkTiming::Observed; }
    void publish(const PublishedMeasurement& p) override {
        std::lock_guard<std::mutex> lock(mutex_);
        latest_ = p;
        if (p.m.valid) lastValid_ = p;
    }
    // The last publication (sequence 0: none yet) and the last valid one.
    [[nodiscard]] PublishedMeasurement latest() const {
        std::lock_guard<std::mutex> lock(mutex_);
        return latest_;
    }
    [[nodiscard]] PublishedMeasurement lastValid() const {
        std::lock_guard<std::mutex> lock(mutex_);
        return lastValid_;
    }

  private:
    mutable std::mutex mutex_;
    PublishedMeasurement latest_, lastValid_;
};

// Every publication of its timing, in order. Thread-safe like LatestMeasurement.
class CollectingSink final : public MeasurementSink {
  public:
    explicit CollectingSink(size_t reserve = 0, SinkTiming timing = SinkTiming::Complete) : timing_(timing) {
        all_.reserve(reserve);
    }
    [[nodiscard]] SinkTiming timing() const override { return timing_; }
    void publish(const PublishedMeasurement& p) override {
        std::lock_guard<std::mutex> lock(mutex_);
        all_.push_back(p);
    }
    [[nodiscard]] std::vector<PublishedMeasurement> all() const {
        std::lock_guard<std::mutex> lock(mutex_);
        return all_;
    }

  private:
    SinkTiming timing_;
    mutable std::mutex mutex_;
    std::vector<PublishedMeasurement> all_;
};

// The measurement CSV (docs/formats.md, the same rows as `hotgauge measure`), one row per
// measured pair, each written whole as it is published so a reader can follow it (`tail -f`).
// Publications without a pair (a camera down) are not rows: the file lists measured pairs. The
// file mechanics (append across restarts, whole rows, counted failures, rotation) are
// io::CsvAppender's. publish() on the publish thread; rowsNotWritten() and writing() from any.
class CsvFileSink final : public MeasurementSink {
  public:
    // Appends to the file (a new or empty one gets the header; one with another header is
    // refused). "" or why not.
    [[nodiscard]] std::string open(const std::string& path, const io::CsvAppenderOptions& options = {});
    void publish(const PublishedMeasurement& p) override;
    // Rows that could not be written (disk full, ...) since open().
    [[nodiscard]] std::int64_t rowsNotWritten() const { return file_.rowsNotWritten(); }
    // False while rows fail to be written.
    [[nodiscard]] bool writing() const { return file_.writing(); }

  private:
    io::CsvAppender file_;
};

}  // namespace hotgauge::pipeline
