// Modbus TCP request handling without sockets: bytes in, one response out, against a RegisterTable.
// The server runs every connection's input through it; the fuzzer (fuzz/) runs arbitrary bytes through it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "io/modbus_table.h"

namespace hotgauge::io::modbus {

// Sizes from the Modbus messaging on TCP/IP implementation guide V1.0b §3.1.3 and the application protocol
// specification V1.1b3 §4.1: MBAP header 7 bytes (transaction id, protocol id, length, unit id), PDU at most
// 253 bytes, so an ADU is at most 260 bytes and the length field (unit id + PDU) is 2..254.
inline constexpr size_t kMbapSize = 7;
inline constexpr size_t kMaxPdu = 253;
inline constexpr size_t kMaxAdu = kMbapSize + kMaxPdu;
// The guide §4.4.2: a server on TCP/IP is addressed by its IP address, so the unit identifier is not
// significant and clients send 0xFF; we answer it as well as the configured unit id.
inline constexpr uint8_t kUnitIdNotSignificant = 0xFF;
inline constexpr uint16_t kMaxReadQuantity = 125;   // FC 03/04: 0x007D (spec §6.3, §6.4)
inline constexpr uint16_t kMaxWriteQuantity = 123;  // FC 16: 0x007B (spec §6.12)

enum class Frame {
    Incomplete,  // not a whole frame yet (nothing consumed): wait for more bytes
    Answered,    // one request consumed, its response (normal or exception) appended to out
    Dropped,     // one request for another unit id (not ours, not 0xFF) consumed, not answered
    Deferred,    // one write consumed; its response goes to the LaterReply when its handler finishes
    Malformed,   // the stream cannot be trusted from here on: close the connection
};

// Why a well-framed request was not served, for the counts and the first-of-each log line.
enum class Refusal {
    None,
    WrongUnit,    // for another unit id: dropped, not answered
    BadFunction,  // exception 01
    BadAddress,   // exception 02: outside the table, or a write outside the writable ranges
    BadQuantity,  // exception 03 for the quantity or the FC 16 byte count
    ByHandler,    // a write handler refused the value (its code: 03, 04)
};

struct FrameOutcome {
    Frame frame = Frame::Incomplete;
    size_t consumed = 0;      // bytes of the input the frame took (Answered, Dropped)
    uint8_t exception = 0;    // the exception code answered, 0 for a normal response
    const char* reason = "";  // why it is Malformed, for the log
    Refusal refusal = Refusal::None;
    // The request, for a log line that says what was refused (Answered, Dropped).
    uint8_t unitId = 0, function = 0;
    uint16_t start = 0, quantity = 0;
};

// Looks at the frame at the front of `in` and handles it: a read is answered from the table, a write goes
// through RegisterTable::write. Rules (docs/modbus.md): protocol id must be 0 and the length 2..254, else
// Malformed as soon as the header's first 6 bytes are in; for FC 03/04/06 the PDU must be exactly 5 bytes and
// for FC 16 exactly 6 + its byte count (known once 13 bytes are in) — a length that disagrees means the
// client frames differently from us, so Malformed too. Within a well-framed request: unknown function code →
// exception 01; quantity 0 or too many, FC 16 byte count ≠ 2 × quantity → 03; range past the table or not
// writable → 02; a write handler's refusal → its code. Reentrant (the table is thread-safe).
//
// A server that must not wait for a write handler (one that keeps the value on disk first) gives
// `later`: a write whose handler defers is then Deferred, and its complete response ADU (normal or
// exception) is passed to `later`, once, from the thread that finished it. Without `later`, such a
// write is waited for.
using LaterReply = std::function<void(std::vector<uint8_t> response)>;
[[nodiscard]] FrameOutcome handleFrame(std::span<const uint8_t> in, RegisterTable& table, uint8_t unitId,
                                       std::vector<uint8_t>& out, const LaterReply& later = {});

}  // namespace hotgauge::io::modbus
