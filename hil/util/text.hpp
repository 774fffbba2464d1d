// Helpers shared by the report writers (JUnit, JSON, summary, report pages): UTF-8 checking and
// one escaping walk (so a report never carries bytes its format forbids), locale-independent
// number formatting and atomic file writes (so a CI reader never sees half a report).
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace hil::util {

/// Decodes the UTF-8 sequence starting at s[i]. Returns the code point and sets `length` to
/// its byte count, or returns -1 (length 1) when s[i] does not start a well-formed sequence:
/// a stray continuation byte, a truncated sequence, an overlong form, a UTF-16 surrogate or a
/// value above U+10FFFF.
[[nodiscard]] std::int32_t decodeUtf8(std::string_view s, std::size_t i,
                                      std::size_t& length) noexcept;

/// Appends the four characters `\xNN` (lowercase hex): how every report writes a byte its
/// format cannot carry (control characters in XML and on the terminal, invalid UTF-8), so the
/// byte's value stays readable instead of vanishing into U+FFFD.
void appendByteEscape(std::string& out, unsigned char byte);

/// appendByteEscape for each byte of `bytes` (a character its format cannot carry at all).
void appendByteEscapes(std::string& out, std::string_view bytes);

/// Appends JSON's `\uXXXX` (lowercase hex) for a code point below U+10000.
void appendUnicodeEscape(std::string& out, std::int32_t code_point);

/// Appends `text` to `out` one character at a time, a character being a well-formed UTF-8
/// sequence (given with its code point) or a byte that starts none (code point -1, one byte):
/// `escape(out, code_point, bytes)` appends the character's escaped form and returns true, or
/// returns false to have its bytes copied as they are. Each writer's escaping is only that
/// policy: which characters its format cannot carry, and how it writes them instead.
template <typename Escape>
void appendEscaped(std::string& out, std::string_view text, Escape&& escape) {
  for (std::size_t i = 0; i < text.size();) {
    std::size_t n = 1;
    const std::int32_t code_point = decodeUtf8(text, i, n);
    const std::string_view bytes = text.substr(i, n);
    if (!escape(out, code_point, bytes)) out.append(bytes);
    i += n;
  }
}

/// The shortest decimal text that reads back as exactly `v` ("0.1", "1e+21", "-0"), in the C
/// locale whatever the process locale is. Non-finite values give "nan", "inf", "-inf".
[[nodiscard]] std::string shortestNumber(double v);

/// `v` with exactly `decimals` digits after the point ("2.100"), locale-independent;
/// non-finite values give "nan", "inf", "-inf".
[[nodiscard]] std::string fixedNumber(double v, int decimals);

/// Writes `content` to `path` so that a reader sees either the previous file or the complete
/// new one: it goes to a temporary file in the same folder, is flushed to disk and renamed
/// over `path` (rename is atomic within a file system). Missing parent folders are created.
/// Throws std::runtime_error naming the path and the system's reason; the temporary file is
/// removed on failure.
void writeFileAtomically(const std::filesystem::path& path, std::string_view content);

}  // namespace hil::util
