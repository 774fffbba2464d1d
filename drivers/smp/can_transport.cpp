#include "drivers/smp/can_transport.hpp"

#include <fcntl.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "drivers/smp/smp_protocol.hpp"

namespace hil::drivers::smp {

namespace {

[[noreturn]] void fail(const std::string& what, int err) {
  throw std::runtime_error(what + ": " + std::strerror(err));
}

}  // namespace

CanTransport CanTransport::openSocketCan(const std::string& interface, std::uint8_t first_module,
                                         std::size_t count) {
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) {
    const int err = errno;
    if (err == EAFNOSUPPORT || err == EPROTONOSUPPORT) {
      throw std::runtime_error(
          "cannot open a SocketCAN socket (socket(PF_CAN, SOCK_RAW, CAN_RAW)): " +
          std::string(std::strerror(err)) +
          ": this kernel has no CAN sockets (module can/can_raw not loaded or not built); on a "
          "machine with CAN load can_raw and bring up '" +
          interface +
          "' (or a vcan), or use `hil bench --emulator`, which runs the driver over a socket pair");
    }
    fail("socket(PF_CAN, SOCK_RAW, CAN_RAW)", err);
  }
  CanTransport t(fd);
  const unsigned index = ::if_nametoindex(interface.c_str());
  if (index == 0) fail("no CAN interface '" + interface + "' (if_nametoindex)", errno);
  // Only the modules' replies and diagnosis reach this socket: one filter each, exact id.
  std::vector<can_filter> filters;
  for (std::size_t i = 0; i < count && first_module + i <= 0xFF; ++i) {
    const auto id = static_cast<std::uint8_t>(first_module + i);
    filters.push_back({canIdOf(Origin::kModule, id), CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG});
    filters.push_back(
        {canIdOf(Origin::kDiagnosis, id), CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG});
  }
  if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, filters.data(),
                   static_cast<socklen_t>(filters.size() * sizeof(can_filter))) != 0) {
    fail("setsockopt(CAN_RAW_FILTER) on '" + interface + "'", errno);
  }
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(index);
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    fail("bind CAN_RAW to '" + interface + "'", errno);
  }
  return t;
}

CanTransport CanTransport::connectUnix(const std::string& path) {
  sockaddr_un addr{};
  if (path.empty() || path.size() >= sizeof addr.sun_path) {
    throw std::runtime_error("Unix socket path '" + path + "' is empty or longer than " +
                             std::to_string(sizeof addr.sun_path - 1) + " bytes");
  }
  addr.sun_family = AF_UNIX;
  std::memcpy(addr.sun_path, path.data(), path.size());
  const int fd = ::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0);
  if (fd < 0) fail("socket(AF_UNIX, SOCK_SEQPACKET)", errno);
  CanTransport t(fd);  // closes fd if anything below throws
  // Blocking connect: a Unix socket connects at once or fails (no handshake to wait for).
  if (::connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    fail("connect to the Unix socket '" + path + "'", errno);
  }
  const int flags = ::fcntl(fd, F_GETFL);
  if (flags < 0 || ::fcntl(fd, F_SETFL, flags | O_NONBLOCK) != 0) {
    fail("O_NONBLOCK on the Unix socket '" + path + "'", errno);
  }
  return t;
}

CanTransport CanTransport::adopt(int fd) {
  if (fd < 0) throw std::runtime_error("CanTransport::adopt: no descriptor");
  CanTransport t(fd);
  int type = 0;
  socklen_t len = sizeof type;
  if (::getsockopt(fd, SOL_SOCKET, SO_TYPE, &type, &len) != 0) {
    fail("CanTransport::adopt: descriptor is not a socket", errno);
  }
  if (type != SOCK_SEQPACKET && type != SOCK_RAW) {
    throw std::runtime_error(
        "CanTransport::adopt: socket is neither SOCK_SEQPACKET nor SOCK_RAW (frame boundaries "
        "would be lost)");
  }
  const int flags = ::fcntl(fd, F_GETFL);
  if (flags < 0 || ::fcntl(fd, F_SETFL, flags | O_NONBLOCK) != 0) {
    fail("CanTransport::adopt: O_NONBLOCK", errno);
  }
  return t;
}

CanTransport::~CanTransport() { close(); }

CanTransport& CanTransport::operator=(CanTransport&& other) noexcept {
  if (this != &other) {
    close();
    fd_ = std::exchange(other.fd_, -1);
  }
  return *this;
}

void CanTransport::close() noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

IoResult CanTransport::send(const can_frame& frame) noexcept {
  if (fd_ < 0) return IoResult::kClosed;
  const ssize_t n = ::send(fd_, &frame, sizeof frame, MSG_DONTWAIT | MSG_NOSIGNAL);
  if (n == static_cast<ssize_t>(sizeof frame)) return IoResult::kOk;
  if (n >= 0) return IoResult::kError;  // a datagram socket never sends part of a frame
  if (errno == EAGAIN || errno == EWOULDBLOCK || errno == ENOBUFS || errno == EINTR) {
    return IoResult::kWouldBlock;  // ENOBUFS: the CAN interface's tx queue is full
  }
  if (errno == EPIPE || errno == ECONNRESET || errno == ENOTCONN || errno == ENETDOWN ||
      errno == ENXIO || errno == ENODEV || errno == EBADF) {
    return IoResult::kClosed;
  }
  return IoResult::kError;
}

IoResult CanTransport::receive(can_frame& frame) noexcept {
  if (fd_ < 0) return IoResult::kClosed;
  // Larger than CANFD_MTU, so a CAN FD frame or any stray datagram is seen as the wrong size.
  alignas(can_frame) std::array<std::uint8_t, 128> buffer;
  const ssize_t n = ::recv(fd_, buffer.data(), buffer.size(), MSG_DONTWAIT);
  if (n == static_cast<ssize_t>(sizeof frame)) {
    std::memcpy(&frame, buffer.data(), sizeof frame);
    return IoResult::kOk;
  }
  // 0 on a SOCK_SEQPACKET socket is the peer's orderly close (CAN_RAW never returns 0).
  if (n == 0) return IoResult::kClosed;
  if (n > 0) return IoResult::kBadSize;
  if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) return IoResult::kWouldBlock;
  if (errno == ECONNRESET || errno == ENETDOWN || errno == ENXIO || errno == ENODEV ||
      errno == EBADF) {
    return IoResult::kClosed;
  }
  return IoResult::kError;
}

bool CanTransport::waitReadable(int timeout_ms) const noexcept {
  if (fd_ < 0) return false;
  pollfd p{fd_, POLLIN, 0};
  return ::poll(&p, 1, timeout_ms) > 0 && (p.revents & (POLLIN | POLLHUP)) != 0;
}

std::pair<int, int> makeSocketPair() {
  int fds[2] = {-1, -1};
  if (::socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_NONBLOCK | SOCK_CLOEXEC, 0, fds) != 0) {
    fail("socketpair(AF_UNIX, SOCK_SEQPACKET)", errno);
  }
  return {fds[0], fds[1]};
}

}  // namespace hil::drivers::smp
