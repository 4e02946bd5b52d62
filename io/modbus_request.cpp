// Modbus TCP framing and the four function codes hotgauge serves (03, 04, 06, 16), written from the specs.
#include "io/modbus_request.h"

#include <algorithm>
#include <array>

namespace hotgauge::io::modbus {
namespace {

constexpr uint8_t kReadHolding = 0x03, kReadInput = 0x04, kWriteSingle = 0x06, kWriteMultiple = 0x10;
constexpr uint8_t kIllegalFunction = 0x01, kIllegalAddress = 0x02, kIllegalValue = 0x03;

uint16_t be16(const uint8_t* p) { return static_cast<uint16_t>((p[0] << 8) | p[1]); }

void put16(std::vector<uint8_t>& out, uint16_t v) {
    out.push_back(static_cast<uint8_t>(v >> 8));
    out.push_back(static_cast<uint8_t>(v & 0xFF));
}

// Response MBAP: transaction id and unit id echoed, protocol 0, length = unit id + PDU.
void putHeader(std::vector<uint8_t>& out, const uint8_t* request, size_t pduSize) {
    out.push_back(request[0]);
    out.push_back(request[1]);
    put16(out, 0);
    put16(out, static_cast<uint16_t>(1 + pduSize));
    out.push_back(request[6]);
}

// What the outcome says of the request itself (unit, function, start, quantity).
FrameOutcome describe(const uint8_t* request, FrameOutcome o) {
    o.unitId = request[6];
    o.function = request[7];
    if (o.function == kReadHolding || o.function == kReadInput || o.function == kWriteMultiple) {
        o.start = be16(request + kMbapSize + 1);
        o.quantity = be16(request + kMbapSize + 3);
    } else if (o.function == kWriteSingle) {
        o.start = be16(request + kMbapSize + 1);
        o.quantity = 1;
    }
    return o;
}

FrameOutcome exceptionResponse(const uint8_t* request, size_t frameSize, uint8_t code, Refusal why,
                               std::vector<uint8_t>& out) {
    putHeader(out, request, 2);
    out.push_back(static_cast<uint8_t>(request[7] | 0x80));
    out.push_back(code);
    FrameOutcome o{Frame::Answered, frameSize, code, ""};
    o.refusal = why;
    return describe(request, o);
}

// The response to FC 06 or FC 16: the request's header and first five PDU bytes (function, address and
// value or quantity: both echo them), or the exception.
void appendWriteResponse(const uint8_t* request, uint8_t code, std::vector<uint8_t>& out) {
    if (code != 0) {
        putHeader(out, request, 2);
        out.push_back(static_cast<uint8_t>(request[7] | 0x80));
        out.push_back(code);
        return;
    }
    putHeader(out, request, 5);
    out.insert(out.end(), request + kMbapSize, request + kMbapSize + 5);
}

// A write the table refused: 02 is the table's own (no writable range), anything else the handler's.
Refusal writeRefusal(uint8_t code) {
    return code == kIllegalAddress ? Refusal::BadAddress : Refusal::ByHandler;
}

// A write through the table, answered now or, with `later`, when its handler finishes.
FrameOutcome writeThrough(const uint8_t* p, size_t frameSize, RegisterTable& table, uint16_t start,
                          std::span<const uint16_t> words, const LaterReply& later,
                          std::vector<uint8_t>& out) {
    uint8_t code = 0;
    if (later) {
        std::array<uint8_t, kMbapSize + 5> request{};
        std::copy(p, p + request.size(), request.begin());
        code = table.write(start, words, [request, later](uint8_t c) {
            std::vector<uint8_t> response;
            appendWriteResponse(request.data(), c, response);
            later(std::move(response));
        });
        if (code == RegisterTable::kDeferred) return describe(p, {Frame::Deferred, frameSize, 0, ""});
    } else {
        code = table.write(start, words);
    }
    if (code != 0) return exceptionResponse(p, frameSize, code, writeRefusal(code), out);
    appendWriteResponse(p, 0, out);
    return describe(p, {Frame::Answered, frameSize, 0, ""});
}

FrameOutcome malformed(const char* reason) { return {Frame::Malformed, 0, 0, reason}; }

// PDU size a function code's request must have, or 0 when it depends on the byte count (FC 16) or is not
// ours.
size_t fixedPduSize(uint8_t fc) {
    switch (fc) {
        case kReadHolding:
        case kReadInput:
        case kWriteSingle:
            return 5;
        default:
            return 0;
    }
}

}  // namespace

FrameOutcome handleFrame(std::span<const uint8_t> in, RegisterTable& table, uint8_t unitId,
                         std::vector<uint8_t>& out, const LaterReply& later) {
    // The header is judged as soon as its fields are in: a client sending garbage is closed at once instead
    // of holding a slot while we wait for a length's worth of bytes.
    if (in.size() < 6) return {};
    const uint8_t* p = in.data();
    if (be16(p + 2) != 0) return malformed("protocol id is not 0");
    const uint16_t length = be16(p + 4);
    if (length < 2) return malformed("MBAP length below 2 (no function code)");
    if (length > 1 + kMaxPdu) return malformed("MBAP length above 254 (PDU over 253 bytes)");
    const size_t pduSize = length - 1u;
    const size_t frameSize = kMbapSize + pduSize;
    if (in.size() >= kMbapSize + 1) {
        const uint8_t fc = p[7];
        const size_t fixed = fixedPduSize(fc);
        if (fixed != 0 && pduSize != fixed) return malformed("MBAP length disagrees with the function code");
        if (fc == kWriteMultiple) {
            if (pduSize < 6) return malformed("FC 16 shorter than its fixed fields");
            if (in.size() >= kMbapSize + 6 && pduSize != 6u + p[12])
                return malformed("MBAP length disagrees with the FC 16 byte count");
        }
    }
    if (in.size() < frameSize) return {};
    if (p[6] != unitId && p[6] != kUnitIdNotSignificant) {
        FrameOutcome o{Frame::Dropped, frameSize, 0, ""};
        o.refusal = Refusal::WrongUnit;
        return describe(p, o);
    }

    const uint8_t fc = p[7];
    const uint8_t* pdu = p + kMbapSize;
    switch (fc) {
        case kReadHolding:
        case kReadInput: {
            const uint16_t start = be16(pdu + 1), quantity = be16(pdu + 3);
            if (quantity == 0 || quantity > kMaxReadQuantity)
                return exceptionResponse(p, frameSize, kIllegalValue, Refusal::BadQuantity, out);
            std::array<uint16_t, kMaxReadQuantity> words{};
            if (!table.read(start, std::span<uint16_t>(words.data(), quantity)))
                return exceptionResponse(p, frameSize, kIllegalAddress, Refusal::BadAddress, out);
            putHeader(out, p, 2u + 2u * quantity);
            out.push_back(fc);
            out.push_back(static_cast<uint8_t>(2 * quantity));
            for (uint16_t i = 0; i < quantity; ++i) put16(out, words[i]);
            return {Frame::Answered, frameSize, 0, ""};
        }
        case kWriteSingle: {
            // The normal response echoes the request (spec §6.6).
            const uint16_t start = be16(pdu + 1), value = be16(pdu + 3);
            return writeThrough(p, frameSize, table, start, std::span<const uint16_t>(&value, 1), later, out);
        }
        case kWriteMultiple: {
            const uint16_t start = be16(pdu + 1), quantity = be16(pdu + 3);
            const uint8_t byteCount = pdu[5];
            if (quantity == 0 || quantity > kMaxWriteQuantity || byteCount != 2u * quantity)
                return exceptionResponse(p, frameSize, kIllegalValue, Refusal::BadQuantity, out);
            std::array<uint16_t, kMaxWriteQuantity> words{};
            for (uint16_t i = 0; i < quantity; ++i) words[i] = be16(pdu + 6 + 2 * i);
            return writeThrough(p, frameSize, table, start, std::span<const uint16_t>(words.data(), quantity),
                                later, out);
        }
        default:
            return exceptionResponse(p, frameSize, kIllegalFunction, Refusal::BadFunction, out);
    }
}

}  // namespace hotgauge::io::modbus
