// SvhEmulator: the hand side of the SVH serial protocol on a pseudo-terminal, for tests,
// benchmarks and bench runs without the hand.
//
// The constructor opens a pty pair (posix_openpt, grantpt, unlockpt, ptsname; raw mode) and
// starts a thread (std::jthread) that waits on the master side (ppoll, at most 1 ms), parses
// the host's frames with svh::StreamParser, answers every one like the hand (same index and
// address; GETs with the value, SETs with the value now in force, target commands with the
// feedback) and steps the channel physics once per elapsed millisecond (the hand's 1 ms position
// loop). The driver opens slavePath() like a serial device.
//
// Channel physics sit behind ChannelPhysics so the Bullet-simulated SVH can replace the simple
// default (SimpleChannelPhysics): position follows the target at a bounded speed (dwmx ticks per
// 1 ms step), the motor current is proportional to the position error (capped at 30 % of the
// channel's limit in free motion) and, at the hard stop, rises to the limit, which is what
// homing detects. The encoder reads 0 where the channel is at power-on; the hard stop is
// `hard_stop_ticks` away in the channel's homing direction.
//
// Clocking (SvhEmulatorConfig::pumped), as the RDT and SMP emulators do it:
//   - false (default): the thread above, on the wall clock.
//   - true: no thread. The caller's loop calls pump(now) with its own clock (a world stepped at
//     1 kHz, whose simulated hand the physics read): each call reads and answers what the host
//     sent, then runs the 1 ms physics steps that elapsed up to `now` (at most 100; older ones
//     are skipped, not replayed), so the physics are called in the caller's thread only.
//
// Faults: garbage bytes and frames with a bad checksum before the next replies, silence (the
// cable pulled: frames are read and dropped, nothing is answered), and stop() (the process is
// gone: the master side is closed, the slave side hangs up). Every public method is thread-safe.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <mutex>
#include <stop_token>
#include <string>
#include <vector>

#include "drivers/emulator_pump.hpp"
#include "drivers/svh/svh_protocol.hpp"

namespace hil::drivers::svh {

/// What the emulator's controller asks of the physics each 1 ms step, per channel.
struct ChannelDrive {
  std::array<std::int32_t, kChannels> target_ticks{};      ///< position set points [ticks]
  std::array<bool, kChannels> enabled{};                   ///< pwm_active bit, DC-DC, pos_ctrl
  std::array<float, kChannels> dwmx{};                     ///< largest step per 1 ms [ticks]
  std::array<std::int32_t, kChannels> current_limit_mA{};  ///< [mA]
};

/// The channels' mechanics and motors. Called in the emulator thread only.
class ChannelPhysics {
 public:
  virtual ~ChannelPhysics() = default;
  /// Advances 1 ms under `drive`.
  virtual void step(const ChannelDrive& drive) = 0;
  /// New set points arrived between steps (pumped mode): physics whose mechanics live elsewhere
  /// (a simulated hand stepped by its world) pass them on before the next step. Default: none.
  virtual void command(const ChannelDrive& /*drive*/) {}
  /// Encoder positions [ticks] and motor currents [mA] now.
  virtual void measure(std::array<std::int32_t, kChannels>& position_ticks,
                       std::array<std::int16_t, kChannels>& current_mA) const = 0;
};

/// The default model; see the file comment.
class SimpleChannelPhysics final : public ChannelPhysics {
 public:
  /// `hard_stop_ticks[i]`: encoder reading at channel i's hard stop (the encoder starts at 0).
  /// It must lie in the homing direction (sign of kChannelSpecs[i].home.direction).
  explicit SimpleChannelPhysics(const std::array<std::int32_t, kChannels>& hard_stop_ticks);
  void step(const ChannelDrive& drive) override;
  void measure(std::array<std::int32_t, kChannels>& position_ticks,
               std::array<std::int16_t, kChannels>& current_mA) const override;

  /// Free-motion current per tick of position error, as a fraction of the limit [1/tick].
  static constexpr double kCurrentPerErrorTick = 0.3 / 5000.0;
  /// Free-motion current cap, as a fraction of the limit.
  static constexpr double kFreeCurrentFraction = 0.3;
  /// Mechanical travel beyond the channel's soft range on the far side [ticks].
  static constexpr std::int32_t kFarMargin = 10'000;

 private:
  std::array<std::int32_t, kChannels> hard_stop_{};
  std::array<std::int32_t, kChannels> far_stop_{};  // the other mechanical end [ticks]
  std::array<double, kChannels> position_{};        // [ticks]
  std::array<double, kChannels> current_{};         // [mA]
};

struct SvhEmulatorConfig {
  /// Hard stops in encoder ticks for the default physics (ignored when `physics` is given).
  /// Default: 30000 ticks from power-on in each channel's homing direction.
  std::array<std::int32_t, kChannels> hard_stop_ticks{30'000,  30'000, 30'000, -30'000, 30'000,
                                                      -30'000, 30'000, 30'000, 30'000};
  /// Speed until the host sets position settings: largest step per 1 ms [ticks].
  float dwmx{1000.0F};
  std::uint16_t firmware_major{2};
  std::uint16_t firmware_minor{3};
  /// Replaces the default physics (e.g. the Bullet SVH); owned by the emulator.
  std::unique_ptr<ChannelPhysics> physics;
  /// No thread: the caller drives the emulator with pump(now) on its own clock (file comment).
  bool pumped{false};
};

/// One frame the emulator received, in order (target commands are only counted).
struct ReceivedFrame {
  Frame frame;
};

struct SvhEmulatorStats {
  std::uint64_t frames_received{0};   ///< valid frames from the host
  std::uint64_t targets_received{0};  ///< kSetTargetAll / kSetTarget frames
  std::uint64_t replies_sent{0};
  std::uint64_t unknown_commands{0};  ///< valid frames with a code > 0x0C (not answered)
  std::uint64_t dropped_silent{0};    ///< frames read while silent (not answered)
  std::uint64_t write_errors{0};      ///< replies that could not be written whole
  ParserCounters parser;              ///< the host's bad frames
  ControllerState state;              ///< controller state in force
};

class SvhEmulator {
 public:
  /// Opens the pty pair and starts the thread. @throws std::runtime_error naming the call.
  explicit SvhEmulator(SvhEmulatorConfig config = {});
  ~SvhEmulator();
  SvhEmulator(const SvhEmulator&) = delete;
  SvhEmulator& operator=(const SvhEmulator&) = delete;

  /// The serial device the driver opens (the pty's slave side), e.g. for "svh://" + path.
  [[nodiscard]] const std::string& slavePath() const noexcept { return slave_path_; }

  /// `count` bytes of garbage (no sync byte among them) are written before the next reply.
  void injectGarbage(std::uint32_t count);
  /// The next `count` replies go out with checksum1 off by one.
  void injectBadChecksum(std::uint32_t count);
  /// Unplugged (true): frames are read and dropped, nothing is answered, physics keep running.
  void setSilent(bool silent);
  /// The hand is gone: thread stopped, master side closed. Idempotent.
  void stop();

  /// Pumped mode only (ignored otherwise): answers what the host sent and runs the physics
  /// steps due up to `now` [ns on the caller's clock; never decreasing]. No blocking call, no
  /// exception; no allocation except the first few non-target frames' log (received()).
  void pump(std::int64_t now) noexcept;

  [[nodiscard]] SvhEmulatorStats stats() const;
  /// Every non-target frame received so far, in order (at most 4096 are kept).
  [[nodiscard]] std::vector<ReceivedFrame> received() const;
  /// Encoder positions [ticks] and currents [mA] as of the last physics step.
  void measure(std::array<std::int32_t, kChannels>& position_ticks,
               std::array<std::int16_t, kChannels>& current_mA) const;
  /// Targets in force [ticks].
  [[nodiscard]] std::array<std::int32_t, kChannels> targets() const;

 private:
  void run(std::stop_token stop);
  void receiveAvailable();  // reads (at most 16 reads) and answers what the host sent
  void handle(const Frame& frame);
  void reply(const Frame& frame);
  void stepPhysics(std::int64_t steps);

  SvhEmulatorConfig config_;
  int master_fd_{-1};
  std::string slave_path_;
  int slave_keepalive_fd_{-1};  // keeps the slave side open so the master never sees a hang-up
  std::int64_t tick_ms_{-1};    // pumped: the caller's millisecond of the last physics step

  mutable std::mutex mutex_;  // guards everything below
  std::unique_ptr<ChannelPhysics> physics_;
  ChannelDrive drive_;
  std::array<PositionSettings, kChannels> position_settings_{};
  std::array<CurrentSettings, kChannels> current_settings_{};
  EncoderScalings scalings_{};
  std::array<std::int32_t, kChannels> position_ticks_{};
  std::array<std::int16_t, kChannels> current_mA_{};
  std::uint32_t garbage_pending_{0};
  std::uint32_t bad_checksum_pending_{0};
  bool silent_{false};
  SvhEmulatorStats stats_;
  std::vector<ReceivedFrame> received_;
  StreamParser parser_;  // emulator thread only (stats_.parser copies its counters)

  EmulatorThread thread_;  // last: started after everything it uses exists
};

}  // namespace hil::drivers::svh
