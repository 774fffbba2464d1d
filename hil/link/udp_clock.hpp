// Round-trip time and clock offset between the two stations from the datagrams' stamps (NTP's
// on-wire calculation, RFC 5905 section 8), and from them each message's one-way latency.
//
// On the receiving side B, a datagram from peer A carries three stamps, and B adds a fourth:
//   t1 = echo_tx  when B sent the datagram A echoes          [B's clock]
//   t2 = echo_rx  when A accepted it                         [A's clock]
//   t3 = t_tx     when A sent this datagram                  [A's clock]
//   t4 =          when B accepted this datagram              [B's clock]
// round trip  delta = (t4 - t1) - (t3 - t2)          (time on the wire, A's holding time taken out)
// offset      theta = ((t2 - t1) + (t3 - t4)) / 2    (A's clock minus B's clock)
// theta is exact when both ways take equally long; its error is at most delta / 2. As NTP's
// clock filter does, the estimate is the theta of the sample with the smallest delta among the
// last kWindow (the one least disturbed by queueing).
//
// A message stamped `sent` by A (its own clock) and taken by B at t_rx is then
//   latency = t_rx - (sent - theta)
// old. Since the endpoint's stamps are taken when datagrams actually leave and arrive, delta
// holds no injected latency and theta stays exact under asymmetric impairments, while the
// message latency includes everything from the sender's hand-over to the receiver's poll (the
// injected delay too): what link/up/latency and link/down/latency are to show.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "controllers/device_types.hpp"

namespace hil::link {

using controllers::TimeNs;

class ClockEstimator {
 public:
  static constexpr std::size_t kWindow = 8;  ///< samples the offset is chosen from

  /// Adds one sample; refused (false, nothing changes) when delta < 0, which real stamps of
  /// one clock pair cannot give (a garbled or mismatched echo).
  bool add(TimeNs t1, TimeNs t2, TimeNs t3, TimeNs t4) noexcept;

  [[nodiscard]] bool valid() const noexcept { return count_ > 0; }
  /// The newest sample's round trip [s]; NaN before the first.
  [[nodiscard]] double rtt() const noexcept;
  /// The smallest round trip in the window [s]; NaN before the first sample.
  [[nodiscard]] double minRtt() const noexcept;
  /// Peer's clock minus own clock, of the window's smallest-delta sample [s]; NaN before.
  [[nodiscard]] double offset() const noexcept;
  /// One-way latency of a message stamped `sent` by the peer and received at `received` [s];
  /// NaN before the first sample.
  [[nodiscard]] double oneWayLatency(TimeNs sent, TimeNs received) const noexcept;
  [[nodiscard]] std::uint64_t samples() const noexcept { return count_; }
  [[nodiscard]] std::uint64_t refused() const noexcept { return refused_; }

 private:
  struct Sample {
    std::int64_t delta_ns;
    double theta_ns;
  };
  [[nodiscard]] const Sample* best() const noexcept;

  std::array<Sample, kWindow> ring_{};
  std::uint64_t count_{0};
  std::uint64_t refused_{0};
};

}  // namespace hil::link
