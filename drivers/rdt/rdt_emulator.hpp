// RdtEmulator: the sensor side of RDT (an OnRobot Compute Box with a HEX-E, or an ATI Net F/T)
// on a UDP socket bound to a loopback address (127.0.0.1 unless configured), for tests, benchmarks and bench runs without hardware.
//
// It runs in its own thread (std::jthread). Each wake-up it answers every pending request and,
// while streaming, sends one record per period on absolute CLOCK_MONOTONIC deadlines
// (clock_nanosleep TIMER_ABSTIME, as hil::runtime::Pacer does), so lateness never accumulates;
// it wakes at least every 1 ms to answer requests promptly. After a late wake-up it sends the
// records that fell due (at most 16), as a sensor with its own clock would deliver them late.
//
// Requests (rdt_protocol.hpp): stop; start realtime (data = sample count, 0 = infinite; the
// sender becomes the stream's owner, as on the real box a second start redirects the stream);
// software bias (data != 0: zero the output at the current load, data 0: bias off, OnRobot's
// meaning; ATI's bias is the data != 0 case); filter (first-order low-pass at the code's
// cut-off, applied at the output rate); rate (period in ms); reset threshold latch (accepted,
// no effect). Buffered and multi-unit starts are not emulated (the HEX-E has neither); they and
// malformed requests are counted and ignored.
//
// The true wrench comes from a WrenchSource called once per record (in the emulator's thread,
// or in pump()). By default it is a constant (setWrench) plus seeded Gaussian noise. A
// SampleSource (sample_source) replaces it with a value and a status word per record: that is how
// the scenario engine backs the emulator with the Bullet sensor (hil/devices/emulation.hpp).
//
// Clocking (RdtEmulatorConfig::pumped):
//   - false (default): the thread above, on the wall clock.
//   - true: no thread. The caller's loop calls pump(now) with its own clock (the simulation's
//     time, which runs faster or slower than the wall clock); each call answers every pending
//     request and sends at most one record: the one due at `now`. Records are due on the sensor's
//     own sampling grid, the multiples of the period on the caller's clock (a start request
//     sends its first record at once, then the grid continues), so a 500 Hz sensor pumped by a
//     1 kHz lockstep loop sends at the even milliseconds, where a simulated 500 Hz sensor
//     samples. Deadlines the caller did not pump are skipped (stats().skipped), never replayed:
//     the data of an instant nobody simulated does not exist. Loopback UDP delivers before
//     sendto() returns, so a record sent by pump(t) is read by the driver's next read(): the
//     run is deterministic. Requests are answered only inside pump().
//
// Faults: malformed datagrams, sequence gaps, a status word, silence ("unplugged": neither
// answers nor sends, the socket stays bound), and stop() (the process is gone: socket closed).
// Every control method is thread-safe.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <mutex>
#include <random>
#include <stop_token>

#include "controllers/device_types.hpp"
#include "drivers/emulator_pump.hpp"
#include "drivers/rdt/rdt_protocol.hpp"

namespace hil::drivers::rdt {

using controllers::TimeNs;

/// Returns the true S_F [N, N, N, Nm, Nm, Nm] at emulator time `t` [ns since start]. Called in
/// the emulator's thread, once per record, under the emulator's lock: it must be quick and must
/// not call back into the emulator.
using WrenchSource = std::function<std::array<double, 6>(TimeNs t)>;

/// One sample of a SampleSource: the true wrench and the status word the sensor reports with it.
struct RdtSample {
  std::array<double, 6> S_F{};  ///< [N, N, N, Nm, Nm, Nm] in the sensor frame S
  std::uint32_t status{0};      ///< 0 = healthy; ORed with setStatus()'s word
};

/// Returns the sample at emulator time `t` [ns] (pumped: the caller's clock). Same rules as
/// WrenchSource; when set it replaces both WrenchSource and the default source.
using SampleSource = std::function<RdtSample(TimeNs t)>;

/// Status word bit 31, which the emulator's sources set while they have no valid sample (a
/// simulated sensor before its first 500 Hz sample, or stopped): the driver then reports kFault
/// and keeps no wrench, as a station treats a simulated sensor that reports kDisconnected. Real
/// sensors use other bits of the word (ATI 0x80010000: monitor warning); any nonzero word is a
/// fault to the driver.
inline constexpr std::uint32_t kStatusNoSample = 0x8000'0000u;

struct RdtEmulatorConfig {
  std::uint16_t port{0};  ///< UDP port; 0 = ephemeral (see port())
  /// IPv4 address to bind, host byte order: 127.0.0.0/8 only (anything else throws), so an
  /// emulator never listens beyond loopback. Default 127.0.0.1.
  std::uint32_t loopback_address{0x7F00'0001};
  std::uint32_t rate_hz{500};            ///< output rate until a kSetRate request [Hz], 1..1000
  Scaling scaling{kHexEScaling};         ///< counts per unit put on the wire
  Filter filter{Filter::kNone};          ///< sensor-side low-pass until a kSetFilter request
  WrenchSource source;                   ///< empty: the default constant + noise source below
  std::array<double, 6> S_F_constant{};  ///< default source: constant [N, N, N, Nm, Nm, Nm]
  double force_noise_std{0.0};           ///< default source: white noise per axis [N]
  double torque_noise_std{0.0};          ///< default source: white noise per axis [Nm]
  std::uint64_t seed{1};                 ///< default source: std::mt19937_64 seed
  std::uint32_t first_sequence{1};  ///< rdt_sequence of the first record of the emulator's life
  SampleSource sample_source;       ///< when set: replaces `source` and the default source
  /// The source already applies the sensor-side low-pass (a simulated sensor with its own
  /// filter): filter requests are recorded (stats().filter_code) but not applied a second time.
  bool source_filters{false};
  /// No thread: the caller drives the emulator with pump(now) on its own clock (file comment).
  bool pumped{false};
};

/// Malformed datagram kinds the emulator can send in place of a record.
enum class Malformed : std::uint8_t {
  kEmpty,      ///< 0 bytes
  kTruncated,  ///< the first 20 bytes of a record
  kOversize,   ///< a record plus 4 bytes (40)
  kHuge,       ///< 200 bytes (more than the driver's receive buffer)
};

struct RdtEmulatorStats {
  std::uint64_t records_sent{0};
  std::uint64_t malformed_sent{0};
  std::uint64_t requests{0};      ///< well-formed requests received
  std::uint64_t bad_requests{0};  ///< malformed or unsupported requests, ignored
  std::uint64_t starts{0};
  std::uint64_t stops{0};
  std::uint64_t bias_requests{0};
  std::uint64_t late_wakeups{0};  ///< wake-ups more than a period late (records sent late)
  std::uint64_t skipped{0};       ///< records never sent: more than 16 periods late (pumped:
                                  ///< deadlines between two pump() calls)
  TimeNs max_late{0};             ///< worst lateness of a record behind its deadline [ns]
  std::uint32_t rate_hz{0};       ///< output rate now [Hz]
  std::uint32_t filter_code{0};   ///< Filter code now
  bool streaming{false};
  bool biased{false};
};

class RdtEmulator {
 public:
  /// Binds loopback_address:port and starts the thread (not when pumped). @throws std::runtime_error if
  /// the bind fails.
  explicit RdtEmulator(RdtEmulatorConfig config = {});
  /// Stops the thread and closes the socket.
  ~RdtEmulator();
  RdtEmulator(const RdtEmulator&) = delete;
  RdtEmulator& operator=(const RdtEmulator&) = delete;

  [[nodiscard]] std::uint16_t port() const noexcept { return port_; }

  /// Pumped mode only (ignored otherwise): answers every pending request and sends the record
  /// due at `now` [ns on the caller's clock; never decreasing]. Real-time: no allocation, no
  /// blocking call (MSG_DONTWAIT), no exception; the source is called at most once.
  void pump(TimeNs now) noexcept;

  /// Default source: the constant true wrench from now on [N, N, N, Nm, Nm, Nm].
  void setWrench(const std::array<double, 6>& S_F);
  /// The next `count` datagrams of the stream are `kind` instead of records (they take no
  /// sequence number).
  void injectMalformed(Malformed kind, std::uint32_t count = 1);
  /// The next record's rdt_sequence skips `missing` numbers (as if that many were lost).
  void injectGap(std::uint32_t missing);
  /// Status word of the following records (0 = healthy).
  void setStatus(std::uint32_t status);
  /// Unplugged (true): requests are lost and records are not sent until plugged back (false).
  /// The sensor keeps running behind the pulled cable: it keeps sampling and numbering records
  /// (so the stream resumes with a jump in rdt_sequence) and keeps its stream owner.
  void setSilent(bool silent);
  /// The emulator is gone: thread stopped, socket closed. Idempotent.
  void stop();

  [[nodiscard]] RdtEmulatorStats stats() const;

 private:
  void run(std::stop_token stop);
  void serviceRequests(TimeNs t);
  void handle(const Request& request, const void* from, unsigned from_len, TimeNs t);
  void sendRecord(TimeNs t);
  void sendMalformed(Malformed kind);
  std::array<double, 6> trueWrench(TimeNs t);
  RdtSample trueSample(TimeNs t);

  RdtEmulatorConfig config_;
  int fd_{-1};
  std::uint16_t port_{0};
  TimeNs t_start_{0};

  mutable std::mutex mutex_;  // guards everything below that the control methods touch
  std::array<double, 6> S_F_constant_{};
  std::uint32_t malformed_pending_{0};
  Malformed malformed_kind_{Malformed::kTruncated};
  std::uint32_t gap_pending_{0};
  std::uint32_t status_{0};
  bool silent_{false};
  RdtEmulatorStats stats_;

  // Emulator thread only.
  std::array<unsigned char, 128> owner_{};  // sockaddr_storage of the stream's owner
  unsigned owner_len_{0};
  std::uint32_t remaining_{0};  // records left of a finite stream (0 = infinite)
  std::uint32_t sequence_;
  std::uint32_t ft_sequence_{0};
  TimeNs period_{2'000'000};            // [ns]
  TimeNs next_send_{0};                 // deadline [ns]: CLOCK_MONOTONIC, or pump()'s clock
  std::array<double, 6> S_F_bias_{};    // subtracted from the output while biased
  std::array<double, 6> S_F_output_{};  // the last value put on the wire, before bias
  std::array<double, 6> S_F_filtered_{};
  bool filter_primed_{false};
  std::mt19937_64 rng_;
  std::normal_distribution<double> unit_normal_{0.0, 1.0};

  EmulatorThread thread_;  // last: started after everything it uses exists
};

}  // namespace hil::drivers::rdt
