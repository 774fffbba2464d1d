#include "hil/link/udp_key.hpp"

#include <fcntl.h>
#include <sodium.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>

namespace hil::link {
namespace {

std::string octal(mode_t mode) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "%04o", static_cast<unsigned>(mode & 07777));
  return buf;
}

// Closes on every path out, including a throw.
struct Fd {
  int fd;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

}  // namespace

void writeKeyFile(const std::string& path) {
  if (!cryptoReady()) throw KeyFileError(path + ": libsodium could not be initialised");
  // O_EXCL: never replace a key; 0600 from the start (fchmod below undoes a umask that took
  // the owner's bits), so the key is never readable by others, not even briefly.
  Fd f{::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC | O_NOFOLLOW, 0600)};
  if (f.fd < 0) {
    if (errno == EEXIST) {
      throw KeyFileError(path + ": exists; refusing to overwrite a key (remove it first)");
    }
    throw KeyFileError(path + ": cannot create: " + std::strerror(errno));
  }
  std::array<std::uint8_t, kKeySize> key{};
  randombytes_buf(key.data(), key.size());
  const bool ok = ::fchmod(f.fd, 0600) == 0 &&
                  ::write(f.fd, key.data(), key.size()) == static_cast<ssize_t>(key.size()) &&
                  ::fsync(f.fd) == 0;
  const int err = errno;
  sodium_memzero(key.data(), key.size());
  if (!ok) {
    ::unlink(path.c_str());
    throw KeyFileError(path + ": cannot write: " + std::strerror(err));
  }
}

Key readKeyFile(const std::string& path) {
  Fd f{::open(path.c_str(), O_RDONLY | O_CLOEXEC)};
  if (f.fd < 0) throw KeyFileError(path + ": cannot open key file: " + std::strerror(errno));
  // fstat on the open file: what is checked is what is read.
  struct stat st {};
  if (::fstat(f.fd, &st) != 0) {
    throw KeyFileError(path + ": cannot stat key file: " + std::strerror(errno));
  }
  if (!S_ISREG(st.st_mode)) throw KeyFileError(path + ": key file is not a regular file");
  if ((st.st_mode & 077) != 0) {
    throw KeyFileError(path + ": key file has mode " + octal(st.st_mode) +
                       ", readable or writable by group or others; it must be 0600 (chmod 600 " +
                       path + ")");
  }
  if (st.st_size != static_cast<off_t>(kKeySize)) {
    throw KeyFileError(path + ": key file has " + std::to_string(st.st_size) +
                       " bytes; it must be exactly " + std::to_string(kKeySize) +
                       " (write one with hil keygen)");
  }
  std::array<std::uint8_t, kKeySize> b{};
  std::size_t got = 0;
  while (got < b.size()) {
    const ssize_t n = ::read(f.fd, b.data() + got, b.size() - got);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      sodium_memzero(b.data(), b.size());
      throw KeyFileError(path + ": key file shorter than " + std::to_string(kKeySize) +
                         " bytes when read");
    }
    got += static_cast<std::size_t>(n);
  }
  Key key(b);
  sodium_memzero(b.data(), b.size());
  return key;
}

}  // namespace hil::link
