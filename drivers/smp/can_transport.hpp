// CanTransport: a file descriptor that carries one `struct can_frame` (16 bytes, CAN_MTU) per
// read and per write. Two kinds of descriptor fit:
//   - a SocketCAN CAN_RAW socket bound to an interface (can0, vcan0): the real bus;
//   - one end of socketpair(AF_UNIX, SOCK_SEQPACKET): keeps message boundaries, so a test, a
//     benchmark or `hil bench --emulator` puts the emulator on the other end and the driver
//     code runs unchanged (this machine's kernel refuses AF_CAN with EAFNOSUPPORT);
//   - a SOCK_SEQPACKET Unix socket connected to a path (smp+unix://PATH): the same records,
//     one can_frame per datagram, with the modules in another process (`hil emulate`).
// That is the whole seam: the driver only calls send()/receive(); which descriptor it got is
// decided at configure time.
//
// Real-time: send() and receive() are non-blocking (the descriptor is O_NONBLOCK), noexcept and
// allocation-free. The constructors run off the loop and throw std::runtime_error naming the
// call and errno.
#pragma once

#include <linux/can.h>

#include <cstdint>
#include <string>
#include <utility>

namespace hil::drivers::smp {

enum class IoResult : std::uint8_t {
  kOk,          ///< one frame sent / received
  kWouldBlock,  ///< nothing pending (receive) or the queue is full (send)
  kBadSize,     ///< received a datagram that is not 16 bytes (dropped)
  kClosed,      ///< the peer closed (socketpair EOF, EPIPE) or the interface went down
  kError,       ///< any other errno
};

class CanTransport {
 public:
  CanTransport() = default;
  /// Opens socket(PF_CAN, SOCK_RAW, CAN_RAW), binds it to `interface` (ifindex by name) and
  /// installs receive filters for 0x700 + id and 0x300 + id of modules first..first+count-1.
  /// @throws std::runtime_error; on a kernel without CAN sockets (EAFNOSUPPORT) the message
  /// says so and points at the socketpair seam.
  static CanTransport openSocketCan(const std::string& interface, std::uint8_t first_module,
                                    std::size_t count);
  /// Connects socket(AF_UNIX, SOCK_SEQPACKET) to `path` (a listening socket: `hil emulate
  /// smp+unix://PATH`). @throws std::runtime_error naming the path and errno (ENOENT: nothing
  /// there; ECONNREFUSED: a socket file nobody listens on).
  static CanTransport connectUnix(const std::string& path);
  /// Takes ownership of `fd` (e.g. one end of makeSocketPair()), makes it non-blocking.
  /// @throws std::runtime_error if fd < 0 or it is not a SOCK_SEQPACKET / SOCK_RAW socket.
  static CanTransport adopt(int fd);

  ~CanTransport();
  CanTransport(CanTransport&& other) noexcept : fd_(std::exchange(other.fd_, -1)) {}
  CanTransport& operator=(CanTransport&& other) noexcept;
  CanTransport(const CanTransport&) = delete;
  CanTransport& operator=(const CanTransport&) = delete;

  [[nodiscard]] bool isOpen() const noexcept { return fd_ >= 0; }
  [[nodiscard]] int fd() const noexcept { return fd_; }
  void close() noexcept;

  /// Real-time. Sends one frame (MSG_DONTWAIT | MSG_NOSIGNAL).
  [[nodiscard]] IoResult send(const can_frame& frame) noexcept;
  /// Real-time. Receives one frame if one is pending.
  [[nodiscard]] IoResult receive(can_frame& frame) noexcept;
  /// Off the loop. Waits up to `timeout_ms` for a frame to be readable; true when one is.
  [[nodiscard]] bool waitReadable(int timeout_ms) const noexcept;

 private:
  explicit CanTransport(int fd) noexcept : fd_(fd) {}
  int fd_{-1};
};

/// socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_NONBLOCK | SOCK_CLOEXEC): first for the host
/// (driver), second for the modules (emulator). @throws std::runtime_error.
[[nodiscard]] std::pair<int, int> makeSocketPair();

}  // namespace hil::drivers::smp
