// RdtFtSensor: the wrist F/T sensor over UDP RDT (OnRobot HEX-E/H via its Compute Box, or an
// ATI Net F/T). See rdt_protocol.hpp for the wire format and the URI, README.md for the choices.
//
// Lifecycle:
//   configure  parses the URI, resolves HOST, opens a non-blocking UDP socket connected to
//              HOST:PORT (so only the sensor's datagrams are received). Throws
//              ConfigurationError naming the URI on any failure.
//   activate   sends rate and filter (when the URI gives them), then "start realtime streaming"
//              with sample_count 0 (infinite), and waits (bounded, `first_record_wait`) for the
//              first well-formed record; throws if none comes.
//   deactivate sends "stop streaming".
//
// read() (real-time: no allocation, no blocking, no exception) drains every pending datagram
// (recvmmsg, bounded number of batches) and keeps the newest record:
//   - a datagram that is not one 36-byte record is counted (malformed) and dropped;
//   - a jump in rdt_sequence is counted (gaps: events, lost: records missing); an older or
//     repeated sequence number is counted (stale) and dropped, so the sample never goes back;
//   - a record whose status word is nonzero is counted (status_errors) and read() returns
//     kFault "sensor status word reports an error" until a healthy record arrives; its wrench
//     is not used;
//   - when no well-formed record arrived for `timeout` (default 100 ms) read() returns
//     kDisconnected "no data from sensor" (with the last sample), and re-sends the start command
//     every `timeout`, so a sensor that comes back (power cycle, new emulator) streams again.
//
// Time: the RDT record carries no time stamp, so a sample is stamped with CLOCK_MONOTONIC [ns]
// at the read() that received it (the bench's wall clock, hil::runtime::monotonicNow()); the
// timeout is measured on the same clock, whatever `now` the caller passes, because a real sensor
// falls silent in wall time.
//
// Not thread-safe: one thread calls read(), the lifecycle calls and setSensorBias().
#pragma once

#include <sys/socket.h>
#include <sys/uio.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include "drivers/ft_sensor.hpp"
#include "drivers/rdt/rdt_protocol.hpp"

namespace hil::drivers {

struct RdtFtSensorConfig {
  /// hexe://HOST[:PORT][?rate=500&filter=15] or netft://...; see rdt_protocol.hpp.
  std::string uri;
  /// No well-formed record for this long -> kDisconnected [ns]. The URI's timeout_ms wins.
  TimeNs timeout{100'000'000};
  /// activate() waits this long for the first record before it throws [ns].
  TimeNs first_record_wait{500'000'000};
  /// At most one malformed-datagram log line per this interval [ns].
  TimeNs log_interval{1'000'000'000};
};

/// What read() has seen since the last activate() (each stream starts from zero; deactivate()
/// prints a summary). Plain counters, read from the loop's thread.
struct RdtCounters {
  std::uint64_t received{0};       ///< well-formed records accepted (newest kept)
  std::uint64_t malformed{0};      ///< datagrams that were not one record, dropped
  std::uint64_t gaps{0};           ///< forward jumps in rdt_sequence (events)
  std::uint64_t lost{0};           ///< records missing across those jumps
  std::uint64_t stale{0};          ///< records with an old or repeated rdt_sequence, dropped
  std::uint64_t status_errors{0};  ///< records with a nonzero status word
  std::uint64_t socket_errors{0};  ///< recv errors other than "nothing pending" (e.g. refused)
  std::uint64_t restarts{0};       ///< start commands re-sent while disconnected
  std::uint32_t last_status{0};    ///< the last nonzero status word seen
  rdt::ParseResult last_malformed{rdt::ParseResult::kOk};
  std::size_t last_malformed_size{0};  ///< [bytes] of the last malformed datagram
};

class RdtFtSensor final : public FtSensor {
 public:
  RdtFtSensor(std::string name, RdtFtSensorConfig config);
  ~RdtFtSensor() override;

  /// Not real-time. Sends the bias command (data 0xFF: on); the sensor zeroes its output at the
  /// current load. @throws ConfigurationError when unconfigured or the send fails.
  void setSensorBias() override;
  /// Not real-time. OnRobot: bias off (data 0x00), the raw output again.
  void clearSensorBias();

  [[nodiscard]] const RdtCounters& counters() const noexcept { return counters_; }
  /// The parsed URI (valid after configure()).
  [[nodiscard]] const rdt::Endpoint& endpoint() const noexcept { return endpoint_; }
  /// The timeout in force [ns] (config, or the URI's timeout_ms).
  [[nodiscard]] TimeNs timeout() const noexcept { return timeout_; }

  /// Real-time. Copies the pending rate-limited log line (NUL-terminated, truncated to `out`)
  /// and clears it; returns false when there is none. Print it off the loop.
  bool takeLogLine(std::span<char> out) noexcept;

 protected:
  void onConfigure() override;
  void onActivate() override;
  void onDeactivate() noexcept override;
  void onShutdown() noexcept override;
  [[nodiscard]] Status doRead(TimeNs now, WrenchSample& sample) override;

 private:
  static constexpr std::size_t kBatch = 16;       // datagrams per recvmmsg call
  static constexpr std::size_t kMaxBatches = 64;  // bounds one read(): 1024 datagrams
  static constexpr std::size_t kBufferSize = 64;  // > 36, so a too-long datagram is seen

  void send(rdt::Command command, std::uint32_t data);  // throws; off the loop
  bool sendNoThrow(rdt::Command command, std::uint32_t data) noexcept;
  void drain(TimeNs t_now) noexcept;
  void accept(std::span<const std::uint8_t> bytes, TimeNs t_now) noexcept;
  void noteMalformed(rdt::ParseResult why, std::size_t size, TimeNs t_now) noexcept;
  void closeSocket() noexcept;

  RdtFtSensorConfig config_;
  rdt::Endpoint endpoint_;
  TimeNs timeout_;
  int fd_{-1};

  // recvmmsg scratch, sized once.
  std::array<std::array<std::uint8_t, kBufferSize>, kBatch> buffers_{};
  std::array<struct iovec, kBatch> iovecs_{};
  std::array<struct mmsghdr, kBatch> messages_{};

  RdtCounters counters_;
  WrenchSample sample_;
  bool have_record_{false};   // a record arrived since activate
  bool resync_{true};         // take the next record's sequence as the new baseline
  bool status_fault_{false};  // the newest record has a nonzero status word
  std::uint32_t last_sequence_{0};
  TimeNs last_valid_{0};    // CLOCK_MONOTONIC of the newest well-formed record [ns]
  TimeNs last_restart_{0};  // CLOCK_MONOTONIC of the last start (re)sent [ns]
  TimeNs last_log_{0};      // CLOCK_MONOTONIC of the last log line [ns]
  std::uint64_t malformed_at_last_log_{0};
  std::array<char, 160> log_line_{};
  bool log_pending_{false};
};

}  // namespace hil::drivers
