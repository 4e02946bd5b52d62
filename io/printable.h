// Input quoted in a log line, made safe to print: a key, a path or a value from a file or a client
// can hold control characters that would forge a second log line or drive the terminal.
#pragma once

#include <cstdio>
#include <string>
#include <string_view>

namespace hotgauge::io {

// `text` with every byte that does not print escaped: \n, \r, \t, \\ and \xNN for the other C0
// controls, DEL, the C1 controls (U+0080..U+009F) and bytes that are not valid UTF-8. Printable
// UTF-8 (a path in another script) stays as it is. Reentrant.
[[nodiscard]] inline std::string printable(std::string_view text) {
    std::string out;
    out.reserve(text.size());
    auto hex = [&out](unsigned char b) {
        char buf[5];
        std::snprintf(buf, sizeof buf, "\\x%02X", b);
        out += buf;
    };
    for (size_t i = 0; i < text.size();) {
        const auto b = static_cast<unsigned char>(text[i]);
        if (b >= 0x20 && b < 0x7F) {
            if (b == '\\') out += '\\';
            out += static_cast<char>(b);
            ++i;
            continue;
        }
        if (b == '\n' || b == '\r' || b == '\t') {
            out += b == '\n' ? "\\n" : b == '\r' ? "\\r" : "\\t";
            ++i;
            continue;
        }
        // A UTF-8 sequence: its length from the lead byte, continuation bytes 10xxxxxx, no overlong
        // two-byte forms; C1 controls (C2 80..C2 9F) do not print either.
        const size_t n = b >= 0xC2 && b <= 0xDF   ? 2
                         : b >= 0xE0 && b <= 0xEF ? 3
                         : b >= 0xF0 && b <= 0xF4 ? 4
                                                  : 0;
        bool ok = n != 0 && i + n <= text.size();
        for (size_t k = 1; ok && k < n; ++k) ok = (static_cast<unsigned char>(text[i + k]) & 0xC0) == 0x80;
        if (ok && n == 2 && b == 0xC2 && static_cast<unsigned char>(text[i + 1]) < 0xA0) ok = false;
        if (ok) {
            out.append(text.substr(i, n));
            i += n;
        } else {
            hex(b);
            ++i;
        }
    }
    return out;
}

}  // namespace hotgauge::io
