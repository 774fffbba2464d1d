// SmpEmulator: the modules' side of SMP over CAN frames, on one end of a SOCK_SEQPACKET socket
// pair, for tests, benchmarks and `hil bench --emulator`. The driver takes the other end
// (takeHostFd() -> SmpHandConfig::transport_fd). Or on a connected SOCK_SEQPACKET socket given
// to it (SmpEmulatorConfig::module_fd: `hil emulate smp+unix://PATH` accepts one per host).
//
// One emulated module per hand channel, ids first_module .. first_module + modules - 1. A thread
// (std::jthread) waits on its end (ppoll, at most 1 ms), reassembles the host's frames with
// smp::FrameParser, answers like a module, steps the mechanics once per elapsed millisecond and
// sends the streamed states when due. Each module:
//   - CMD_ACK: clears a latched error, "OK". CMD_STOP: holds where it is, "OK".
//   - CMD_FAST_STOP: holds where it is, latches ERROR_FAST_STOP (0xD9), "OK" and a CMD_ERROR
//     impulse on 0x300 + id; every move is refused with that code until CMD_ACK.
//   - CMD_REFERENCE: "OK", then drives toward the open mechanical stop at the reference speed
//     until the motor current reaches 90 % of its limit (the stop), takes that position as zero,
//     sets the referenced bit and holds there (0 = open).
//   - MOVE_POS p [deg from zero]: refused with INFO_NOT_REFERENCED before referencing,
//     INFO_WRONG_PARAMETER for a non-finite p, ERROR_SOFT_LOW / ERROR_SOFT_HIGH outside
//     [0, soft_max_deg]; else the target, answered with the estimated time [s].
//   - GET_STATE period mode: one state now; period > 0: also one every period (>= 1 ms, on the
//     emulator's 1 ms tick) until a GET_STATE with period 0. State = the values the mode asks
//     for (position from zero [deg], velocity [deg/s], current [A]), the state byte
//     (referenced, moving, error, position reached) and the error code.
//   - Any other command: failure INFO_UNKNOWN_COMMAND. Wrong D-Len for a known command:
//     failure INFO_MESSAGE_LENGTH.
//
// Mechanics behind ModulePhysics (so a Bullet-backed hand can replace the default): the default
// SimpleModulePhysics moves each module toward its target at a bounded speed; the motor current
// is proportional to the position error (capped at 30 % of the limit in free motion) and, pushing
// against a mechanical stop, equals the limit. Positions there are mechanical: 0 = the open stop,
// travel_deg = the closed stop; a module powers on at power_on_deg (its encoder then reads 0,
// until the reference run sets the zero at the open stop).
//
// Clocking (SmpEmulatorConfig::pumped):
//   - false (default): the thread above, on the wall clock.
//   - true: no thread. The caller's loop calls pump(now) with its own clock (the simulation's
//     time). Each call receives and answers every pending frame (at most kMaxFramesPerPump),
//     hands a changed drive to the physics at once (ModulePhysics::command), and runs the 1 ms
//     ticks that elapsed up to `now` (at most kMaxCatchUpTicks; older ones are skipped, not
//     replayed: tick_ms = now / 1 ms after every call). Streamed states are due on the grid of
//     their period (tick multiples of the period, a module's own stream clock), so a 10 ms
//     stream pumped by a 1 kHz lockstep loop reports at the instants where a 100 Hz loop reads
//     the hand. A socket pair delivers before send() returns: a state sent by pump(t) is read by
//     the driver's next read(), deterministically.
//
// Faults: injectMalformed(n) sends n malformed frames (cycling through: wrong length, an orphan
// fragment END, a foreign identifier, an RTR frame, a D-Len mismatch, a fragment sequence cut
// short) before the next reply; injectError(i, code) latches an error in module i and sends the
// CMD_ERROR impulse; setSilent(true) reads and drops everything and sends nothing (cable pulled,
// mechanics keep running); stop() closes the emulator's end (the driver sees the peer gone).
// Every public method is thread-safe.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <mutex>
#include <span>
#include <stop_token>
#include <vector>

#include "drivers/emulator_pump.hpp"
#include "drivers/smp/can_transport.hpp"
#include "drivers/smp/smp_protocol.hpp"

namespace hil::drivers::smp {

/// What each module's controller asks of the mechanics for the next 1 ms.
struct ModuleDrive {
  double target_deg{0};       ///< mechanical set point [deg]
  double speed_deg_s{0};      ///< largest speed [deg/s]
  double current_limit_A{0};  ///< [A]
  bool powered{true};         ///< false: motor off, current 0, the module stays put
};
/// What the mechanics report.
struct ModuleMeasure {
  double position_deg{0};    ///< mechanical position [deg] (0 = open stop)
  double velocity_deg_s{0};  ///< [deg/s]
  double current_A{0};       ///< motor current [A], signed
};

/// The modules' mechanics and motors. Called in the emulator thread only.
class ModulePhysics {
 public:
  virtual ~ModulePhysics() = default;
  /// Advances 1 ms; drive.size() is the module count.
  virtual void step(std::span<const ModuleDrive> drive) = 0;
  virtual void measure(std::span<ModuleMeasure> out) const = 0;
  /// Pumped emulator: a message changed the drive (MOVE_POS, STOP, ...) between ticks. Physics
  /// that the caller advances itself (a simulated hand stepped with the world) take the new
  /// targets now, so a command reaches them before the caller's next physics step. Default:
  /// nothing (the next step() sees the drive).
  virtual void command(std::span<const ModuleDrive> /*drive*/) {}
};

/// The default model; see the file comment.
class SimpleModulePhysics final : public ModulePhysics {
 public:
  /// `power_on_deg[i]`: module i's mechanical position at power-on; `travel_deg`: the closed
  /// stop (the open stop is 0).
  SimpleModulePhysics(std::span<const double> power_on_deg, double travel_deg);
  void step(std::span<const ModuleDrive> drive) override;
  void measure(std::span<ModuleMeasure> out) const override;

  /// Free-motion current at this position error, as a fraction of the limit per degree.
  static constexpr double kCurrentPerErrorDeg = 0.3 / 5.0;
  static constexpr double kFreeCurrentFraction = 0.3;

 private:
  double travel_deg_;
  std::vector<ModuleMeasure> state_;
};

struct SmpEmulatorConfig {
  std::uint8_t first_module{12};
  std::size_t modules{5};                  ///< 1..kMaxModules
  double speed_deg_s{360.0};               ///< MOVE_POS speed [deg/s]
  double reference_speed_deg_s{180.0};     ///< reference run speed [deg/s]
  double current_limit_A{0.4};             ///< every module's current limit [A]
  double soft_max_deg{90.0002};            ///< upper software limit from zero [deg] (1.5708 rad)
  double travel_deg{95.0};                 ///< default physics: closed mechanical stop [deg]
  double power_on_deg{20.0};               ///< default physics: position at power-on [deg]
  bool referenced_at_start{false};         ///< modules start referenced (zero at the open stop)
  std::unique_ptr<ModulePhysics> physics;  ///< replaces the default physics; owned
  /// No thread: the caller drives the emulator with pump(now) on its own clock (file comment).
  bool pumped{false};
  /// >= 0: the modules' end is this descriptor (a connected SOCK_SEQPACKET socket, e.g. one
  /// accepted on a Unix socket at a path, as `hil emulate smp+unix://` does), owned by the
  /// emulator from construction on; no socket pair is made and takeHostFd() returns -1.
  int module_fd{-1};
};

struct SmpEmulatorStats {
  std::uint64_t messages{0};     ///< valid messages from the host
  std::uint64_t moves{0};        ///< MOVE_POS received
  std::uint64_t states_sent{0};  ///< GET_STATE replies (requested and streamed)
  std::uint64_t oks_sent{0};
  std::uint64_t failures_sent{0};
  std::uint64_t impulses_sent{0};  ///< CMD_ERROR on 0x300 + id
  std::uint64_t malformed_sent{0};
  std::uint64_t dropped_silent{0};  ///< messages read while silent
  std::uint64_t send_blocked{0};    ///< frames the socket would not take (lost)
  std::uint64_t bad_size{0};        ///< datagrams from the host that were not 16 bytes
  ParserCounters parser;            ///< the host's frames
};

/// One non-MOVE_POS message the emulator received, in order.
struct ReceivedMessage {
  Message message;
};

class SmpEmulator {
 public:
  /// Creates the socket pair and starts the thread (not when pumped). @throws std::runtime_error.
  explicit SmpEmulator(SmpEmulatorConfig config = {});

  static constexpr std::size_t kMaxFramesPerPump = 256;
  static constexpr std::int64_t kMaxCatchUpTicks = 100;

  /// Pumped mode only (ignored otherwise): answers what the host sent and runs the ticks due up
  /// to `now` [ns on the caller's clock; never decreasing]. Real-time: no blocking call, no
  /// exception; no allocation except the first few non-MOVE_POS messages' log (received()).
  void pump(std::int64_t now) noexcept;
  ~SmpEmulator();
  SmpEmulator(const SmpEmulator&) = delete;
  SmpEmulator& operator=(const SmpEmulator&) = delete;

  /// The host's end of the socket pair; the caller owns it from now on (-1 after the first
  /// call).
  [[nodiscard]] int takeHostFd();

  void injectMalformed(std::uint32_t count);
  /// Module `index` (0-based) latches `code` and sends the CMD_ERROR impulse.
  void injectError(std::size_t index, ErrorCode code);
  void setSilent(bool silent);
  /// The modules are gone: thread stopped, the emulator's end closed. Idempotent.
  void stop();

  [[nodiscard]] SmpEmulatorStats stats() const;
  /// Every non-MOVE_POS message received so far (at most 4096 kept).
  [[nodiscard]] std::vector<ReceivedMessage> received() const;
  /// Module `index`'s state as it would report it now (position from zero).
  [[nodiscard]] ModuleState moduleState(std::size_t index) const;
  /// Module `index`'s target from zero [deg].
  [[nodiscard]] double targetDeg(std::size_t index) const;
  [[nodiscard]] const SmpEmulatorConfig& config() const noexcept { return config_; }

 private:
  struct Module {
    double zero_deg{0};  // mechanical position of the reported zero
    bool referenced{false};
    bool referencing{false};
    std::uint8_t error{0};  // ErrorCode latched
    double period_s{0};     // streamed state period (0: none)
    std::uint8_t mode{0};
    std::int64_t next_state_ms{0};
    bool pos_reached{false};
  };

  void run(std::stop_token stop);
  void handle(const Message& message);                               // mutex_ held
  void reply(const Message& message);                                // mutex_ held
  void sendMalformed();                                              // mutex_ held
  void step();                                                       // mutex_ held: 1 ms
  void receiveAll(CanTransport& transport, std::size_t max_frames);  // mutex_ held
  std::int64_t nextStateTick(std::int64_t period_ms) const;          // mutex_ held
  ModuleState stateOf(std::size_t index) const;                      // mutex_ held

  SmpEmulatorConfig config_;
  int host_fd_{-1};
  int module_fd_{-1};
  std::int64_t tick_ms_{0};

  mutable std::mutex mutex_;  // guards everything below
  std::unique_ptr<ModulePhysics> physics_;
  std::vector<ModuleDrive> drive_;
  std::vector<ModuleMeasure> measure_;
  std::vector<Module> modules_;
  std::uint32_t malformed_pending_{0};
  std::uint32_t malformed_kind_{0};
  bool silent_{false};
  SmpEmulatorStats stats_;
  std::vector<ReceivedMessage> received_;
  FrameParser parser_;
  bool drive_changed_{false};  // handle() changed drive_ since the physics last saw it
  CanTransport pump_rx_;       // pumped: the receiving end (a dup of module_fd_)

  EmulatorThread thread_;  // last: started after everything it uses exists
};

}  // namespace hil::drivers::smp
