// What the fuzz targets of the file readers check on every error message they catch.
#pragma once

#include <cstddef>
#include <cstdlib>
#include <string_view>

namespace hil::fuzz {

/// A broken property: abort, so libFuzzer keeps the input as a crash.
inline void check(bool ok) {
  if (!ok) std::abort();
}

/// `message` is "SOURCE:LINE:COLUMN: reason" with LINE, COLUMN >= 1 and a reason; also
/// "SOURCE: reason" when `unpositioned_ok` (a reader's message for a node without a mark).
inline void checkPositionedMessage(std::string_view message, std::string_view source,
                                   bool unpositioned_ok) {
  check(message.substr(0, source.size()) == source && message.size() > source.size() &&
        message[source.size()] == ':');
  std::string_view m = message.substr(source.size() + 1);
  if (unpositioned_ok && m.substr(0, 1) == " ") {
    check(m.size() > 1);
    return;
  }
  for (int field = 0; field < 2; ++field) {
    std::size_t digits = 0;
    while (digits < m.size() && m[digits] >= '0' && m[digits] <= '9') ++digits;
    check(digits > 0 && m[0] != '0' && digits < m.size() && m[digits] == ':');
    m.remove_prefix(digits + 1);
  }
  check(m.size() > 1 && m[0] == ' ');
}

}  // namespace hil::fuzz
