// One station's end of the link over UDP: a non-blocking socket on a loopback address, sending
// one message type (the operator UpMessage, the avatar DownMessage) for both sides and receiving
// the other. Layers, each in its own header:
//   udp_wire.hpp    the byte layout (versioned, little-endian, field by field)
//   udp_crypto.hpp  XChaCha20-Poly1305 with the pre-shared key, session prefix + counter nonce
//   udp_replay.hpp  the sliding replay window per side; newest / late / replay
//   udp_clock.hpp   round trip, clock offset and one-way latency from the stamps
//   udp_key.hpp     key files
//
// send(now, side, m): the message goes through the side's impairment first, if one is set
// (the very InProcessLink the in-process transport uses, with its seeded latency, jitter,
// loss, reordering and outages, so a scenario's link script means the same on both transports);
// what that releases by `now` is serialized, sealed and sent with one sendto (of several
// released at once only the newest, the one InProcessLink::receive hands out: the receiving
// station sees what it would see in process). service(now)
// releases what is due without sending anything new (call it every cycle when an impairment
// may hold messages). Without an impairment, send() transmits at once.
//
// poll(now): recvfrom until EAGAIN (at most kMaxPerPoll datagrams, so a flood cannot hold the
// loop), each datagram checked in this order and counted under the first cause it fails:
//   header: fewer than 5 bytes -> truncated; magic -> malformed; version -> wrong_version;
//     shorter than the header -> truncated; type not the one received here, side, reserved
//     byte -> malformed; length not exactly this type's -> truncated / oversized
//   tag (with the header as additional data) -> bad_tag
//   payload (a bool byte other than 0/1) -> malformed
//   replay window: seen before or older than the window -> replay; overtaken -> late
//   else: received, the side's newest message; its stamps feed the clock estimator. Without a
//   configured peer, the endpoint answers the address of the newest datagram received (only
//   authentic, fresh ones: a replayed datagram cannot redirect the link).
// receive(side) then hands out the newest message since the last call, like InProcessLink.
//
// Loopback only: any address outside 127.0.0.0/8 and ::1 is refused (UdpLinkError) until the
// two-machine path has been validated.
//
// Real-time: send, service, poll and receive are noexcept and allocation-free (fixed buffers,
// the impairment queues allocated by setImpairment); the constructor and setImpairment allocate
// and may throw.
#pragma once

#include <sys/socket.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "hil/link/in_process_link.hpp"
#include "hil/link/messages.hpp"
#include "hil/link/udp_clock.hpp"
#include "hil/link/udp_crypto.hpp"
#include "hil/link/udp_replay.hpp"
#include "hil/link/udp_wire.hpp"
#include "hil/runtime/rng.hpp"

namespace hil::link {

class UdpLinkError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A numeric loopback address with port: "127.0.0.1:9000", "[::1]:9000".
struct LoopbackAddress {
  sockaddr_storage storage{};
  socklen_t length{0};
};
/// Parses "A.B.C.D:PORT" (A = 127) or "[::1]:PORT". UdpLinkError naming the text and what is
/// wrong otherwise. Port 0 (an ephemeral port) only where `allow_port_zero`.
[[nodiscard]] LoopbackAddress parseLoopbackAddress(const std::string& text, bool allow_port_zero);
[[nodiscard]] std::string toString(const LoopbackAddress& a);

/// The receiving direction's counters (one endpoint receives one direction, both sides).
struct RxCounters {
  std::uint64_t received{0};       ///< authentic and the newest: delivered
  std::uint64_t late{0};           ///< authentic, not seen before, but overtaken: dropped
  std::uint64_t bad_tag{0};        ///< authentication failed (forged, wrong key, altered)
  std::uint64_t replay{0};         ///< authentic but seen before, or older than the window
  std::uint64_t truncated{0};      ///< shorter than its type's size
  std::uint64_t oversized{0};      ///< longer than its type's size
  std::uint64_t malformed{0};      ///< bad magic, type, side, reserved byte or payload byte
  std::uint64_t wrong_version{0};  ///< our magic, another version
};

/// The sending direction's counters (after the impairment; its own counters are separate).
struct TxCounters {
  std::uint64_t sent{0};         ///< datagrams handed to the kernel
  std::uint64_t send_failed{0};  ///< sendto refused them (buffer full, no route)
  std::uint64_t no_peer{0};      ///< nothing to send to yet (no peer configured or heard)
};

struct UdpEndpointConfig {
  std::string bind{"127.0.0.1:0"};  ///< local address; port 0: an ephemeral port
  std::string peer;                 ///< where to send; empty: answer whoever speaks first
  Key key;
};

template <typename Tx, typename Rx>
class UdpEndpoint {
 public:
  static constexpr std::size_t kMaxPerPoll = 64;  ///< datagrams read by one poll()

  /// Opens and binds the socket. UdpLinkError for an address that is not loopback, a peer of
  /// another family, a socket that cannot be bound, or libsodium not initialising.
  explicit UdpEndpoint(const UdpEndpointConfig& config);
  ~UdpEndpoint();
  UdpEndpoint(const UdpEndpoint&) = delete;
  UdpEndpoint& operator=(const UdpEndpoint&) = delete;

  /// The bound port (the ephemeral one when bound to port 0).
  [[nodiscard]] std::uint16_t port() const noexcept { return port_; }
  [[nodiscard]] const wire::Session& session() const noexcept { return sealer_.session(); }

  /// Impairment of one side's outgoing messages (InProcessLink's model and seeded draws).
  void setImpairment(wire::Side side, const LinkParams& params, runtime::Rng rng);
  /// Messages sent in [from, until) are dropped (needs setImpairment first; else ignored).
  void setOutage(wire::Side side, TimeNs from, TimeNs until) noexcept;
  /// A clock to stamp datagrams with when they leave (t_tx), read in transmit; without one the
  /// `now` given to send/service. For a caller whose `now` is a loop's tick time while the
  /// datagram leaves later by the loop's lateness: the clock estimate (udp_clock.hpp) needs the
  /// true departure. `clock(context)` must be noexcept, allocation-free and on the same clock
  /// as the `now` given to poll.
  using StampClock = TimeNs (*)(const void* context) noexcept;
  void setStampClock(StampClock clock, const void* context) noexcept {
    stamp_clock_ = clock;
    stamp_context_ = context;
  }
  /// New parameters for the side's impairment (a scenario's link action; needs setImpairment
  /// first, else ignored). Real-time.
  void setImpairmentParams(wire::Side side, const LinkParams& params) noexcept {
    if (at(side).impairment) at(side).impairment->setParams(params);
  }
  /// The impairment's counters of one side, null without one.
  [[nodiscard]] const LinkCounters* impairmentCounters(wire::Side side) const noexcept;

  /// Real-time. `now` is this station's clock [ns], stamped into the datagram.
  void send(TimeNs now, wire::Side side, const Tx& message) noexcept;
  /// Real-time. Sends what the impairments release by `now`.
  void service(TimeNs now) noexcept;
  /// Real-time. Reads what has arrived; `now` is the receive stamp [ns].
  void poll(TimeNs now) noexcept;
  /// The side's newest message received since the last call.
  [[nodiscard]] std::optional<Rx> receive(wire::Side side) noexcept;

  /// One-way latency of the side's newest received message [s] (NaN before the clock
  /// estimator has a sample: the peer must have heard this endpoint first).
  [[nodiscard]] double latency(wire::Side side) const noexcept { return at(side).latency_s; }
  [[nodiscard]] const ClockEstimator& clock(wire::Side side) const noexcept {
    return at(side).clock;
  }
  [[nodiscard]] const RxCounters& rxCounters() const noexcept { return rx_; }
  [[nodiscard]] const TxCounters& txCounters() const noexcept { return tx_; }
  [[nodiscard]] bool hasPeer() const noexcept { return has_peer_; }

 private:
  struct SideState {
    ReplayWindow window;
    ClockEstimator clock;
    std::optional<Rx> fresh;
    double latency_s{std::numeric_limits<double>::quiet_NaN()};
    TimeNs echo_tx{wire::kNoEcho};  // t_tx of the newest datagram accepted [peer's clock]
    TimeNs echo_rx{0};              // when it was accepted [own clock]
    std::unique_ptr<InProcessLink<Tx>> impairment;
  };
  [[nodiscard]] SideState& at(wire::Side s) noexcept { return sides_[static_cast<std::size_t>(s)]; }
  [[nodiscard]] const SideState& at(wire::Side s) const noexcept {
    return sides_[static_cast<std::size_t>(s)];
  }
  void transmit(TimeNs now, wire::Side side, const Tx& message) noexcept;
  void handle(TimeNs now, std::size_t size, const LoopbackAddress& from) noexcept;

  Key key_;
  Sealer sealer_;
  int fd_{-1};
  std::uint16_t port_{0};
  LoopbackAddress peer_{};
  bool has_peer_{false};
  bool fixed_peer_{false};
  StampClock stamp_clock_{nullptr};
  const void* stamp_context_{nullptr};
  std::array<SideState, 2> sides_;
  RxCounters rx_;
  TxCounters tx_;
  // Fixed buffers: one datagram each way, one payload. The receive buffer is larger than any
  // datagram so that an oversized one is seen as such (recvfrom's MSG_TRUNC gives its length).
  std::array<std::uint8_t, wire::kMaxPayloadSize> payload_{};
  std::array<std::uint8_t, wire::kMaxDatagramSize> tx_buf_{};
  std::array<std::uint8_t, 2048> rx_buf_{};
};

using OperatorEndpoint = UdpEndpoint<UpMessage, DownMessage>;  ///< sends up, receives down
using AvatarEndpoint = UdpEndpoint<DownMessage, UpMessage>;    ///< sends down, receives up

extern template class UdpEndpoint<UpMessage, DownMessage>;
extern template class UdpEndpoint<DownMessage, UpMessage>;

}  // namespace hil::link
