// Key files: exactly 32 raw random bytes, readable by their owner only. `hil keygen FILE` writes
// one; the stations read one (`--key FILE`). Anything else is refused with a KeyFileError naming
// the file and what is wrong, which the hil command turns into exit 2.
#pragma once

#include <stdexcept>
#include <string>

#include "hil/link/udp_crypto.hpp"

namespace hil::link {

class KeyFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Writes 32 fresh random bytes to a new file `path` with mode 0600. Refuses (KeyFileError) an
/// existing file, whatever it holds: a key is never replaced by accident.
void writeKeyFile(const std::string& path);

/// Reads a key file. KeyFileError when it cannot be opened, is not a regular file, grants any
/// permission to group or others (mode & 077: "chmod 600 FILE"), or is not exactly 32 bytes.
[[nodiscard]] Key readKeyFile(const std::string& path);

}  // namespace hil::link
