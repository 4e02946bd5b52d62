// RegisterTable: a mutex-guarded array of words and the ranges clients may write.
#include "io/modbus_table.h"

#include <algorithm>

#include "core/check.h"

namespace hotgauge::io {

RegisterTable::RegisterTable(uint16_t count) : words_(count, 0) {}

void RegisterTable::update(uint16_t start, std::span<const uint16_t> words) {
    // The register map's blocks are fixed at build time: a block past the table is a bug, and
    // serving the table without it would serve stale values as current.
    HG_ASSERT(static_cast<size_t>(start) + words.size() <= words_.size(), "register block past the table");
    std::lock_guard<std::mutex> lock(mutex_);
    std::copy(words.begin(), words.end(), words_.begin() + start);
}

bool RegisterTable::read(uint16_t start, std::span<uint16_t> out) const {
    if (static_cast<size_t>(start) + out.size() > words_.size()) return false;
    std::lock_guard<std::mutex> lock(mutex_);
    std::copy_n(words_.begin() + start, out.size(), out.begin());
    return true;
}

void RegisterTable::setWritable(uint16_t start, uint16_t count, WriteHandler handler) {
    const uint32_t end = std::min<uint32_t>(static_cast<uint32_t>(start) + count, words_.size());
    if (start >= end || !handler) return;
    std::lock_guard<std::mutex> lock(mutex_);
    writable_.push_back({start, end - start, std::move(handler)});
}

uint8_t RegisterTable::write(uint16_t start, std::span<const uint16_t> words) {
    if (words.empty()) return 3;
    const uint32_t end = static_cast<uint32_t>(start) + static_cast<uint32_t>(words.size());
    WriteHandler handler;
    {
        std::lock_guard<std::mutex> lock(mutex_);
        for (const Writable& w : writable_) {
            if (start >= w.start && end <= w.start + w.count) {
                handler = w.handler;
                break;
            }
        }
    }
    if (!handler) return 2;
    return handler(start, words);
}

uint16_t RegisterTable::count() const { return static_cast<uint16_t>(words_.size()); }

}  // namespace hotgauge::io
