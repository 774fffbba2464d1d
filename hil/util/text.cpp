#include "hil/util/text.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <system_error>

namespace hil::util {

std::int32_t decodeUtf8(std::string_view s, std::size_t i, std::size_t& length) noexcept {
  length = 1;
  const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char b0 = byte(i);
  if (b0 < 0x80) return b0;
  std::size_t n = 0;
  std::int32_t cp = 0;
  std::int32_t min = 0;
  if (b0 >= 0xC2 && b0 <= 0xDF) {  // 0xC0 and 0xC1 could only start overlong forms
    n = 2;
    cp = b0 & 0x1F;
    min = 0x80;
  } else if (b0 >= 0xE0 && b0 <= 0xEF) {
    n = 3;
    cp = b0 & 0x0F;
    min = 0x800;
  } else if (b0 >= 0xF0 && b0 <= 0xF4) {  // above 0xF4 only values > U+10FFFF
    n = 4;
    cp = b0 & 0x07;
    min = 0x10000;
  } else {
    return -1;
  }
  if (i + n > s.size()) return -1;
  for (std::size_t k = 1; k < n; ++k) {
    const unsigned char b = byte(i + k);
    if ((b & 0xC0) != 0x80) return -1;
    cp = (cp << 6) | (b & 0x3F);
  }
  if (cp < min || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return -1;
  length = n;
  return cp;
}

namespace {

constexpr char kHex[] = "0123456789abcdef";

}  // namespace

void appendByteEscape(std::string& out, unsigned char byte) {
  out += "\\x";
  out += kHex[byte >> 4];
  out += kHex[byte & 0x0F];
}

void appendByteEscapes(std::string& out, std::string_view bytes) {
  for (const char b : bytes) appendByteEscape(out, static_cast<unsigned char>(b));
}

void appendUnicodeEscape(std::string& out, std::int32_t code_point) {
  out += "\\u";
  for (int shift = 12; shift >= 0; shift -= 4) out += kHex[(code_point >> shift) & 0x0F];
}

namespace {

std::string nonFinite(double v) {
  if (std::isnan(v)) return "nan";
  return v < 0 ? "-inf" : "inf";
}

}  // namespace

std::string shortestNumber(double v) {
  if (!std::isfinite(v)) return nonFinite(v);
  char buf[64];
  // std::to_chars without a precision is the shortest round-trip form and ignores the locale.
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string fixedNumber(double v, int decimals) {
  if (!std::isfinite(v)) return nonFinite(v);
  char buf[400];  // 1e308 in fixed notation has 309 digits
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed, decimals);
  if (r.ec != std::errc{}) return shortestNumber(v);
  return std::string(buf, r.ptr);
}

namespace {

[[noreturn]] void fail(const std::filesystem::path& path, const std::string& what, int err) {
  throw std::runtime_error("cannot write " + path.string() + ": " + what + std::strerror(err));
}

}  // namespace

void writeFileAtomically(const std::filesystem::path& path, std::string_view content) {
  namespace fs = std::filesystem;
  if (path.empty() || !path.has_filename()) {
    throw std::runtime_error("cannot write '" + path.string() + "': not a file name");
  }
  const fs::path parent = path.parent_path();
  if (!parent.empty()) {
    std::error_code ec;
    fs::create_directories(parent, ec);
    if (ec) fail(path, "cannot create the folder " + parent.string() + ": ", ec.value());
  }
  // Same folder as the target, so rename() stays within one file system and is atomic; the
  // pid and a counter keep concurrent writers (several hil processes, several threads) apart.
  static std::atomic<unsigned> counter{0};
  const fs::path tmp =
      path.string() + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++);
  // 0666 minus the umask: the file gets the user's usual permissions (mkstemp would give 0600).
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd < 0) fail(path, "", errno);
  const auto abandon = [&](const std::string& what) {
    const int err = errno;
    ::close(fd);
    ::unlink(tmp.c_str());
    fail(path, what, err);
  };
  std::size_t done = 0;
  while (done < content.size()) {
    const ssize_t n = ::write(fd, content.data() + done, content.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      abandon("");
    }
    done += static_cast<std::size_t>(n);
  }
  // Without fsync a crash shortly after the rename could leave an empty file under the name.
  if (::fsync(fd) != 0) abandon("");
  if (::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    fail(path, "", err);
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    fail(path, "", err);
  }
}

}  // namespace hil::util
