#include "hil/link/udp_endpoint.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

namespace hil::link {
namespace {

[[noreturn]] void fail(const std::string& what) { throw UdpLinkError(what); }

std::uint16_t parsePort(const std::string& text, const std::string& port, bool allow_zero) {
  if (port.empty() || port.size() > 5 ||
      !std::all_of(port.begin(), port.end(), [](char c) { return c >= '0' && c <= '9'; })) {
    fail(text + ": expected ADDR:PORT with a port 0..65535");
  }
  const unsigned long v = std::stoul(port);  // NOLINT(google-runtime-int)
  if (v > 65535) fail(text + ": port " + port + " out of range (0..65535)");
  if (v == 0 && !allow_zero) fail(text + ": port 0 is not an address to send to");
  return static_cast<std::uint16_t>(v);
}

const char* const kLoopbackOnly =
    ": not a loopback address; the link is bound to 127.0.0.0/8 or ::1 only";

}  // namespace

LoopbackAddress parseLoopbackAddress(const std::string& text, bool allow_port_zero) {
  LoopbackAddress a;
  if (!text.empty() && text.front() == '[') {
    const std::size_t close = text.find(']');
    if (close == std::string::npos || close + 1 >= text.size() || text[close + 1] != ':') {
      fail(text + ": expected [IPV6]:PORT");
    }
    const std::string host = text.substr(1, close - 1);
    sockaddr_in6 in6{};
    in6.sin6_family = AF_INET6;
    if (inet_pton(AF_INET6, host.c_str(), &in6.sin6_addr) != 1) {
      fail(text + ": " + host + " is not a numeric IPv6 address");
    }
    if (!IN6_IS_ADDR_LOOPBACK(&in6.sin6_addr)) fail(text + kLoopbackOnly);
    in6.sin6_port = htons(parsePort(text, text.substr(close + 2), allow_port_zero));
    std::memcpy(&a.storage, &in6, sizeof in6);
    a.length = sizeof in6;
    return a;
  }
  const std::size_t colon = text.rfind(':');
  if (colon == std::string::npos) fail(text + ": expected ADDR:PORT (e.g. 127.0.0.1:9000)");
  const std::string host = text.substr(0, colon);
  sockaddr_in in4{};
  in4.sin_family = AF_INET;
  if (inet_pton(AF_INET, host.c_str(), &in4.sin_addr) != 1) {
    fail(text + ": " + host + " is not a numeric IPv4 address (for IPv6: [::1]:PORT)");
  }
  if ((ntohl(in4.sin_addr.s_addr) >> 24) != 127) fail(text + kLoopbackOnly);
  in4.sin_port = htons(parsePort(text, text.substr(colon + 1), allow_port_zero));
  std::memcpy(&a.storage, &in4, sizeof in4);
  a.length = sizeof in4;
  return a;
}

std::string toString(const LoopbackAddress& a) {
  char host[INET6_ADDRSTRLEN] = {};
  if (a.storage.ss_family == AF_INET6) {
    sockaddr_in6 in6{};
    std::memcpy(&in6, &a.storage, sizeof in6);
    inet_ntop(AF_INET6, &in6.sin6_addr, host, sizeof host);
    return "[" + std::string(host) + "]:" + std::to_string(ntohs(in6.sin6_port));
  }
  sockaddr_in in4{};
  std::memcpy(&in4, &a.storage, sizeof in4);
  inet_ntop(AF_INET, &in4.sin_addr, host, sizeof host);
  return std::string(host) + ":" + std::to_string(ntohs(in4.sin_port));
}

template <typename Tx, typename Rx>
UdpEndpoint<Tx, Rx>::UdpEndpoint(const UdpEndpointConfig& config)
    : key_(config.key), sealer_(config.key) {
  if (!cryptoReady()) fail("libsodium could not be initialised (no entropy source?)");
  const LoopbackAddress local = parseLoopbackAddress(config.bind, true);
  if (!config.peer.empty()) {
    peer_ = parseLoopbackAddress(config.peer, false);
    if (peer_.storage.ss_family != local.storage.ss_family) {
      fail(config.peer + ": not of the same address family as " + config.bind);
    }
    has_peer_ = fixed_peer_ = true;
  }
  fd_ = ::socket(local.storage.ss_family, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) fail(std::string("cannot open a UDP socket: ") + std::strerror(errno));
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&local.storage), local.length) != 0) {
    const int err = errno;
    ::close(fd_);
    fail(config.bind + ": cannot bind: " + std::strerror(err));
  }
  LoopbackAddress bound;
  bound.length = sizeof bound.storage;
  ::getsockname(fd_, reinterpret_cast<sockaddr*>(&bound.storage), &bound.length);
  port_ = bound.storage.ss_family == AF_INET6
              ? ntohs(reinterpret_cast<const sockaddr_in6*>(&bound.storage)->sin6_port)
              : ntohs(reinterpret_cast<const sockaddr_in*>(&bound.storage)->sin_port);
}

template <typename Tx, typename Rx>
UdpEndpoint<Tx, Rx>::~UdpEndpoint() {
  if (fd_ >= 0) ::close(fd_);
}

template <typename Tx, typename Rx>
void UdpEndpoint<Tx, Rx>::setImpairment(wire::Side side, const LinkParams& params,
                                        runtime::Rng rng) {
  at(side).impairment = std::make_unique<InProcessLink<Tx>>(params, rng);
}

template <typename Tx, typename Rx>
void UdpEndpoint<Tx, Rx>::setOutage(wire::Side side, TimeNs from, TimeNs until) noexcept {
  if (at(side).impairment) at(side).impairment->setOutage(from, until);
}

template <typename Tx, typename Rx>
const LinkCounters* UdpEndpoint<Tx, Rx>::impairmentCounters(wire::Side side) const noexcept {
  return at(side).impairment ? &at(side).impairment->counters() : nullptr;
}

template <typename Tx, typename Rx>
void UdpEndpoint<Tx, Rx>::send(TimeNs now, wire::Side side, const Tx& message) noexcept {
  SideState& s = at(side);
  if (!s.impairment) {
    transmit(now, side, message);
    return;
  }
  s.impairment->send(now, message);
  if (const std::optional<Tx> due = s.impairment->receive(now)) transmit(now, side, *due);
}

template <typename Tx, typename Rx>
void UdpEndpoint<Tx, Rx>::service(TimeNs now) noexcept {
  for (const wire::Side side : {wire::Side::kLeft, wire::Side::kRight}) {
    SideState& s = at(side);
    if (!s.impairment) continue;
    if (const std::optional<Tx> due = s.impairment->receive(now)) transmit(now, side, *due);
  }
}

template <typename Tx, typename Rx>
void UdpEndpoint<Tx, Rx>::transmit(TimeNs now, wire::Side side, const Tx& message) noexcept {
  if (!has_peer_) {
    ++tx_.no_peer;
    return;
  }
  const SideState& s = at(side);
  wire::Header h;
  h.type = wire::kTypeOf<Tx>;
  h.side = side;
  h.t_tx = stamp_clock_ ? stamp_clock_(stamp_context_) : now;
  h.echo_tx = s.echo_tx;
  h.echo_rx = s.echo_rx;
  constexpr std::size_t kPayload = wire::kPayloadSizeOf<Tx>;
  wire::encodePayload(message, std::span<std::uint8_t, kPayload>(payload_.data(), kPayload));
  const std::size_t n =
      sealer_.seal(h, std::span<const std::uint8_t>(payload_.data(), kPayload), tx_buf_);
  const ssize_t sent = ::sendto(fd_, tx_buf_.data(), n, MSG_DONTWAIT,
                                reinterpret_cast<const sockaddr*>(&peer_.storage), peer_.length);
  if (sent == static_cast<ssize_t>(n) && n > 0) {
    ++tx_.sent;
  } else {
    ++tx_.send_failed;
  }
}

template <typename Tx, typename Rx>
void UdpEndpoint<Tx, Rx>::poll(TimeNs now) noexcept {
  for (std::size_t k = 0; k < kMaxPerPoll; ++k) {
    LoopbackAddress from;
    from.length = sizeof from.storage;
    // MSG_TRUNC: the datagram's real length even when it is longer than the buffer.
    const ssize_t n = ::recvfrom(fd_, rx_buf_.data(), rx_buf_.size(), MSG_DONTWAIT | MSG_TRUNC,
                                 reinterpret_cast<sockaddr*>(&from.storage), &from.length);
    if (n < 0) {
      if (errno == EINTR) continue;
      return;  // EAGAIN: nothing more; anything else: try again next cycle
    }
    handle(now, static_cast<std::size_t>(n), from);
  }
}

template <typename Tx, typename Rx>
void UdpEndpoint<Tx, Rx>::handle(TimeNs now, std::size_t size,
                                 const LoopbackAddress& from) noexcept {
  const std::span<const std::uint8_t> bytes(rx_buf_.data(), std::min(size, rx_buf_.size()));
  wire::Header h;
  Rx m;
  switch (openDatagram(key_, bytes, size, payload_, h, m)) {
    case Refusal::kNone: break;
    case Refusal::kTruncated: ++rx_.truncated; return;
    case Refusal::kOversized: ++rx_.oversized; return;
    case Refusal::kMalformed: ++rx_.malformed; return;
    case Refusal::kWrongVersion: ++rx_.wrong_version; return;
    case Refusal::kBadTag: ++rx_.bad_tag; return;
  }
  SideState& s = at(h.side);
  switch (s.window.accept(h.packet)) {
    case ReplayWindow::Verdict::kReplay: ++rx_.replay; return;
    case ReplayWindow::Verdict::kLate: ++rx_.late; return;
    case ReplayWindow::Verdict::kNewest: break;
  }
  ++rx_.received;
  if (h.echo_tx != wire::kNoEcho) s.clock.add(h.echo_tx, h.echo_rx, h.t_tx, now);
  s.latency_s = s.clock.oneWayLatency(m.sent, now);
  s.echo_tx = h.t_tx;
  s.echo_rx = now;
  s.fresh = m;
  if (!fixed_peer_) {
    peer_ = from;
    has_peer_ = true;
  }
}

template <typename Tx, typename Rx>
std::optional<Rx> UdpEndpoint<Tx, Rx>::receive(wire::Side side) noexcept {
  std::optional<Rx> out;
  out.swap(at(side).fresh);
  return out;
}

template class UdpEndpoint<UpMessage, DownMessage>;
template class UdpEndpoint<DownMessage, UpMessage>;

}  // namespace hil::link
