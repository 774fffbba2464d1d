// Helpers shared by the JUnit, JSON and summary writers: UTF-8 checking (so a report never
// carries bytes its format forbids), locale-independent number formatting and atomic file
// writes (so a CI reader never sees half a report).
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
