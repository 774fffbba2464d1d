// A minimal FCI protocol-5 client for the tests, written from the protocol page's tables (byte
// offsets of RobotState and RobotCommand, the commands' payloads and statuses) and not from the
// server's codec (hil/devices/fci_wire.hpp), so that a layout mistake on either side shows. It
// cannot replace libfranka: it has none of libfranka's control loop, filters, rate limiters,
// exceptions or timing behaviour, and reads only the fields the tests check. Blocking sockets
// with timeouts, loopback only.
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <cstdint>
#include <cstring>
#include <optional>
#include <string>
#include <vector>

namespace hil::test {

inline constexpr std::size_t kStateBytes = 2373;
inline constexpr std::size_t kCommandBytes = 370;

/// Little-endian reads and writes at byte offsets.
template <typename T>
T getAt(const std::uint8_t* p, std::size_t offset) {
  T v;
  std::memcpy(&v, p + offset, sizeof v);
  return v;
}
template <typename T>
void putAt(std::uint8_t* p, std::size_t offset, T v) {
  std::memcpy(p + offset, &v, sizeof v);
}

/// The fields of one RobotState datagram the tests look at (offsets: the protocol page).
struct State {
  std::array<std::uint8_t, kStateBytes> raw{};
  std::uint64_t message_id() const { return getAt<std::uint64_t>(raw.data(), 0); }
  double at(std::size_t offset, std::size_t i) const {
    return getAt<double>(raw.data(), offset + 8 * i);
  }
  double O_T_EE(std::size_t i) const { return at(8, i); }
  double O_T_EE_d(std::size_t i) const { return at(136, i); }
  double F_T_EE(std::size_t i) const { return at(264, i); }
  double EE_T_K(std::size_t i) const { return at(392, i); }
  double F_T_NE(std::size_t i) const { return at(520, i); }
  double NE_T_EE(std::size_t i) const { return at(648, i); }
  double m_ee() const { return at(776, 0); }
  double m_load() const { return at(880, 0); }
  double I_load(std::size_t i) const { return at(888, i); }
  double F_x_Cload(std::size_t i) const { return at(960, i); }
  double elbow(std::size_t i) const { return at(984, i); }
  double tau_J(std::size_t i) const { return at(1016, i); }
  double tau_J_d(std::size_t i) const { return at(1072, i); }
  double q(std::size_t i) const { return at(1184, i); }
  double q_d(std::size_t i) const { return at(1240, i); }
  double dq(std::size_t i) const { return at(1296, i); }
  double dq_d(std::size_t i) const { return at(1352, i); }
  double joint_collision(std::size_t i) const { return at(1568, i); }
  double cartesian_collision(std::size_t i) const { return at(1624, i); }
  double tau_ext_hat_filtered(std::size_t i) const { return at(1672, i); }
  double O_F_ext_hat_K(std::size_t i) const { return at(1728, i); }
  double K_F_ext_hat_K(std::size_t i) const { return at(1776, i); }
  double O_ddP_O(std::size_t i) const { return at(1872, i); }
  double theta(std::size_t i) const { return at(2168, i); }
  std::uint8_t motion_generator_mode() const { return raw[2280]; }
  std::uint8_t controller_mode() const { return raw[2281]; }
  bool error(std::size_t i) const { return raw[2282 + i] != 0; }
  bool reflex_reason(std::size_t i) const { return raw[2323 + i] != 0; }
  bool anyError() const {
    for (std::size_t i = 0; i < 41; ++i) {
      if (error(i)) return true;
    }
    return false;
  }
  /// The wire indices of the flags set in `errors`, for failure messages: "[25 32]".
  std::string errorList() const {
    std::string out = "[";
    for (std::size_t i = 0; i < 41; ++i) {
      if (error(i)) out += (out.size() > 1 ? " " : "") + std::to_string(i);
    }
    return out + "]";
  }
  std::uint8_t robot_mode() const { return raw[2364]; }
  double control_command_success_rate() const { return getAt<double>(raw.data(), 2365); }
};

/// One RobotCommand datagram (offsets: the protocol page).
struct CommandOut {
  std::array<std::uint8_t, kCommandBytes> raw{};
  void message_id(std::uint64_t id) { putAt(raw.data(), 0, id); }
  void q_c(const std::array<double, 7>& q) {
    for (std::size_t i = 0; i < 7; ++i) putAt(raw.data(), 8 + 8 * i, q[i]);
  }
  void dq_c(const std::array<double, 7>& dq) {
    for (std::size_t i = 0; i < 7; ++i) putAt(raw.data(), 64 + 8 * i, dq[i]);
  }
  void finished(bool f) { raw[313] = f ? 1 : 0; }
  void tau_J_d(const std::array<double, 7>& tau) {
    for (std::size_t i = 0; i < 7; ++i) putAt(raw.data(), 314 + 8 * i, tau[i]);
  }
};

/// A TCP message received: the header and the payload.
struct Response {
  std::uint32_t command{0}, command_id{0}, size{0};
  std::vector<std::uint8_t> payload;
  std::uint8_t status() const { return payload.empty() ? 0xFF : payload[0]; }
};

class FciTestClient {
 public:
  /// Connects TCP to address:port and binds a UDP socket on 127.0.0.1 (an ephemeral port).
  FciTestClient(const std::string& address, std::uint16_t port) {
    tcp_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(port);
    ::inet_pton(AF_INET, address.c_str(), &a.sin_addr);
    connected_ = ::connect(tcp_, reinterpret_cast<const sockaddr*>(&a), sizeof a) == 0;
    const int one = 1;
    ::setsockopt(tcp_, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    udp_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_in u{};
    u.sin_family = AF_INET;
    u.sin_addr.s_addr = htonl(0x7F000001);
    ::bind(udp_, reinterpret_cast<const sockaddr*>(&u), sizeof u);
    socklen_t len = sizeof u;
    ::getsockname(udp_, reinterpret_cast<sockaddr*>(&u), &len);
    udp_port_ = ntohs(u.sin_port);
  }
  ~FciTestClient() {
    if (tcp_ >= 0) ::close(tcp_);
    if (udp_ >= 0) ::close(udp_);
  }
  FciTestClient(const FciTestClient&) = delete;
  FciTestClient& operator=(const FciTestClient&) = delete;

  bool tcpConnected() const { return connected_; }
  std::uint16_t udpPort() const { return udp_port_; }
  int udpFd() const { return udp_; }
  int tcpFd() const { return tcp_; }

  /// Sends raw bytes on the TCP connection.
  bool sendRaw(const std::vector<std::uint8_t>& bytes) {
    return ::send(tcp_, bytes.data(), bytes.size(), MSG_NOSIGNAL) ==
           static_cast<ssize_t>(bytes.size());
  }

  /// Sends command `command` with `payload`; returns its command_id.
  std::uint32_t request(std::uint32_t command, const std::vector<std::uint8_t>& payload) {
    std::vector<std::uint8_t> m(12 + payload.size());
    const std::uint32_t id = next_id_++;
    putAt(m.data(), 0, command);
    putAt(m.data(), 4, id);
    putAt(m.data(), 8, static_cast<std::uint32_t>(m.size()));
    std::memcpy(m.data() + 12, payload.data(), payload.size());
    sendRaw(m);
    return id;
  }

  /// The next TCP message, or nullopt on a timeout or a closed connection.
  std::optional<Response> receive(int timeout_ms = 2000) {
    std::array<std::uint8_t, 12> h{};
    if (!readExactly(h.data(), h.size(), timeout_ms)) return std::nullopt;
    Response r;
    r.command = getAt<std::uint32_t>(h.data(), 0);
    r.command_id = getAt<std::uint32_t>(h.data(), 4);
    r.size = getAt<std::uint32_t>(h.data(), 8);
    if (r.size < 12 || r.size > 1 << 26) return std::nullopt;  // the model library is large
    r.payload.resize(r.size - 12);
    if (!r.payload.empty() && !readExactly(r.payload.data(), r.payload.size(), timeout_ms)) {
      return std::nullopt;
    }
    return r;
  }

  /// True when the server closed the connection within `timeout_ms` (reads until EOF).
  bool closedByServer(int timeout_ms = 2000) {
    std::uint8_t b[256];
    for (;;) {
      pollfd p{tcp_, POLLIN, 0};
      if (::poll(&p, 1, timeout_ms) <= 0) return false;
      const ssize_t n = ::recv(tcp_, b, sizeof b, 0);
      if (n == 0) return true;
      if (n < 0) return errno == ECONNRESET;
    }
  }

  /// Connect with `version`; the response.
  std::optional<Response> connect(std::uint16_t version = 5) {
    std::vector<std::uint8_t> p(4);
    putAt(p.data(), 0, version);
    putAt(p.data(), 2, udp_port_);
    const std::uint32_t id = request(0, p);
    std::optional<Response> r = receive();
    if (r && r->command_id != id) return std::nullopt;
    return r;
  }

  /// The next state datagram (any size counted in `size`), or false on a timeout.
  bool receiveState(State& s, int timeout_ms = 1000, ssize_t* size = nullptr) {
    pollfd p{udp_, POLLIN, 0};
    if (::poll(&p, 1, timeout_ms) <= 0) return false;
    sockaddr_in from{};
    socklen_t len = sizeof from;
    const ssize_t n = ::recvfrom(udp_, s.raw.data(), s.raw.size(), MSG_TRUNC,
                                 reinterpret_cast<sockaddr*>(&from), &len);
    if (size) *size = n;
    server_udp_ = from;
    have_server_udp_ = true;
    return n == static_cast<ssize_t>(kStateBytes);
  }

  /// The newest state: drains what is queued, waits for one if none is.
  bool newestState(State& s, int timeout_ms = 1000) {
    if (!receiveState(s, timeout_ms)) return false;
    State next;
    for (;;) {
      pollfd p{udp_, POLLIN, 0};
      if (::poll(&p, 1, 0) <= 0) return true;
      if (receiveState(next, 0)) s = next;
    }
  }

  /// A state sent after this call: what is queued is dropped first (as libfranka's readOnce()
  /// does; a socket buffer that filled up while nobody read holds only old states).
  bool freshState(State& s, int timeout_ms = 1000) {
    drainStates();
    return receiveState(s, timeout_ms);
  }
  /// Drops every state queued.
  void drainStates() {
    State old;
    for (;;) {
      pollfd p{udp_, POLLIN, 0};
      if (::poll(&p, 1, 0) <= 0) return;
      (void)receiveState(old, 0);
    }
  }

  /// Sends `bytes` to the address the states come from.
  void sendDatagram(const std::uint8_t* bytes, std::size_t n) {
    if (!have_server_udp_) return;
    ::sendto(udp_, bytes, n, 0, reinterpret_cast<const sockaddr*>(&server_udp_),
             sizeof server_udp_);
  }
  void send(const CommandOut& c) { sendDatagram(c.raw.data(), c.raw.size()); }

 private:
  bool readExactly(std::uint8_t* out, std::size_t n, int timeout_ms) {
    std::size_t got = 0;
    while (got < n) {
      pollfd p{tcp_, POLLIN, 0};
      if (::poll(&p, 1, timeout_ms) <= 0) return false;
      const ssize_t k = ::recv(tcp_, out + got, n - got, 0);
      if (k <= 0) return false;
      got += static_cast<std::size_t>(k);
    }
    return true;
  }

  int tcp_{-1}, udp_{-1};
  bool connected_{false};
  std::uint16_t udp_port_{0};
  std::uint32_t next_id_{1};
  sockaddr_in server_udp_{};
  bool have_server_udp_{false};
};

}  // namespace hil::test
