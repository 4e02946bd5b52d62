// The register table a Modbus server serves: one array read as input and holding registers, writable ranges.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <span>
#include <vector>

namespace hotgauge::io {

// Thread-safe. Registers 0..count-1 exist; FC 03 and FC 04 read the same content (the map has no separate
// input registers: a PLC programmer may use either function).
class RegisterTable {
  public:
    explicit RegisterTable(uint16_t count);

    // One update: a read of any range sees all of it or none of it (one mutex around both; a block of a
    // measurement is a few dozen words, so readers never wait long). Writing past the table is a bug: the
    // whole update is ignored (asserted in debug builds).
    void update(uint16_t start, std::span<const uint16_t> words);
    // False (out untouched) when start + out.size() goes past the table.
    [[nodiscard]] bool read(uint16_t start, std::span<uint16_t> out) const;

    // Writes by clients (FC 06, FC 16) are accepted only inside ranges given here. The handler gets the
    // whole write and returns 0 (accepted: the handler has applied it, e.g. by calling update()) or a Modbus
    // exception code (3 = illegal data value: not applied). Writes touching any other register: exception 2.
    // A write must lie inside one range (one handler sees it whole). A range past the table is clipped.
    using WriteHandler = std::function<uint8_t(uint16_t start, std::span<const uint16_t> words)>;
    void setWritable(uint16_t start, uint16_t count, WriteHandler handler);

    // A write that finishes on another thread (kept on disk before it is answered, say): the handler
    // returns kDeferred and later calls `done` exactly once, from any thread, with 0 or the exception code;
    // or it answers at once by returning the code (then `done` is not called).
    static constexpr uint8_t kDeferred = 0xFF;
    using Done = std::function<void(uint8_t code)>;
    using DeferrableHandler =
        std::function<uint8_t(uint16_t start, std::span<const uint16_t> words, const Done& done)>;
    void setWritableDeferrable(uint16_t start, uint16_t count, DeferrableHandler handler);

    // A client's write: 0 when the range's handler accepted it, else the Modbus exception code (2 when no
    // writable range holds all of it). The handler runs without the table's lock held, so it may update().
    // A deferred write is waited for.
    [[nodiscard]] uint8_t write(uint16_t start, std::span<const uint16_t> words);
    // The same, but a deferred write returns kDeferred at once and its code goes to `done` (a server
    // thread that must not wait). Any other return: `done` is not called.
    [[nodiscard]] uint8_t write(uint16_t start, std::span<const uint16_t> words, const Done& done);

    [[nodiscard]] uint16_t count() const;

  private:
    struct Writable {
        uint32_t start = 0, count = 0;
        DeferrableHandler handler;
    };
    mutable std::mutex mutex_;
    std::vector<uint16_t> words_;
    std::vector<Writable> writable_;
};

}  // namespace hotgauge::io
