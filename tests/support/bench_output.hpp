// Reading the bench routines' line-oriented output ("key value..." per line) in tests.
#pragma once

#include <limits>
#include <sstream>
#include <string>

namespace hil::test {

/// The first line of `text` that starts with `prefix` followed by a space ("" if none).
inline std::string benchLine(const std::string& text, const std::string& prefix) {
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind(prefix + " ", 0) == 0) return line;
  }
  return "";
}

/// The number `index` places after `key` (0: the token right after it) in the line starting
/// with `prefix`; with an empty `key`, the `index`-th token after the prefix. NaN if missing.
inline double benchField(const std::string& text, const std::string& prefix, const std::string& key,
                         int index = 0) {
  const std::string line = benchLine(text, prefix);
  if (line.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::istringstream in(line.substr(prefix.size()));
  std::string token;
  if (!key.empty()) {
    while (in >> token && token != key) {}
    if (token != key) return std::numeric_limits<double>::quiet_NaN();
  }
  for (int i = 0; i < index; ++i) in >> token;
  double v = 0;
  if (in >> v) return v;
  return std::numeric_limits<double>::quiet_NaN();
}

}  // namespace hil::test
