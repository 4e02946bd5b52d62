// RegisterTable: a mutex-guarded array of words and the ranges clients may write.
#include "io/modbus_table.h"

#include <algorithm>
#include <memory>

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
    if (!handler) return;
    setWritableDeferrable(
        start, count,
        [h = std::move(handler)](uint16_t s, std::span<const uint16_t> w, const Done&) { return h(s, w); });
}

void RegisterTable::setWritableDeferrable(uint16_t start, uint16_t count, DeferrableHandler handler) {
    const uint32_t end = std::min<uint32_t>(static_cast<uint32_t>(start) + count, words_.size());
    if (start >= end || !handler) return;
    std::lock_guard<std::mutex> lock(mutex_);
    writable_.push_back({start, end - start, std::move(handler)});
}

uint8_t RegisterTable::write(uint16_t start, std::span<const uint16_t> words) {
    struct Wait {
        std::mutex m;
        std::condition_variable cv;
        int code = -1;
    };
    auto wait = std::make_shared<Wait>();
    const uint8_t code = write(start, words, [wait](uint8_t c) {
        std::lock_guard<std::mutex> lock(wait->m);
        wait->code = c;
        wait->cv.notify_all();
    });
    if (code != kDeferred) return code;
    std::unique_lock<std::mutex> lock(wait->m);
    wait->cv.wait(lock, [&] { return wait->code >= 0; });
    return static_cast<uint8_t>(wait->code);
}

uint8_t RegisterTable::write(uint16_t start, std::span<const uint16_t> words, const Done& done) {
    if (words.empty()) return 3;
    const uint32_t end = static_cast<uint32_t>(start) + static_cast<uint32_t>(words.size());
    DeferrableHandler handler;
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
    return handler(start, words, done);
}

uint16_t RegisterTable::count() const { return static_cast<uint16_t>(words_.size()); }

}  // namespace hotgauge::io
