// SmpHand: a hand whose channels are Schunk SMP modules on one CAN bus, one module per channel.
// On this bench that is the avatar's left hand, the Schunk SIH (5 channels): see README.md for
// the wiring and for what changes for another CAN hand (the channel table below).
//
// URI: smp+can://INTERFACE?module=ID[&period_ms=P][&timeout_ms=T], or smp+unix://PATH?module=ID
// [...] for the same frames over a Unix SOCK_SEQPACKET socket at PATH (smp_protocol.hpp,
// can_transport.hpp; `hil emulate` serves one); channel i is module ID + i. For tests and `hil bench --emulator`, SmpHandConfig::transport_fd
// hands the driver one end of a SOCK_SEQPACKET socket pair instead of a CAN_RAW socket; the
// INTERFACE of the URI is then only a label.
//
// Lifecycle:
//   configure  opens the transport; per module: CMD_ACK (clears a latched error, "OK"), one
//              GET_STATE; references (CMD_REFERENCE, "OK", then polls GET_STATE until the
//              referenced bit is set and the module stands) the modules not yet referenced, in
//              kReferenceOrder; then asks every module to stream its state (GET_STATE with
//              period P, position + current) and waits for a state from each. Every request
//              waits `reply_wait` for its reply, `retries` times. Throws ConfigurationError
//              naming the URI, module and step on any failure (a failure reply quotes the SMP
//              error code).
//   activate   waits for a fresh state from every module and sends each its measured position
//              (MOVE_POS, answered), so the hand holds and never resumes a stale set point.
//   deactivate nothing is sent: the modules hold their last target; write() is refused.
//   shutdown   asks each module for one state (GET_STATE period 0: ends the stream), closes.
//
// read()/write() (real-time: no allocation, no blocking call, no exception):
//   read() receives every pending frame (at most kMaxFramesPerRead), reassembles, keeps each
//   module's newest state. Status: kDisconnected "CAN transport closed" when the peer is gone
//   (socket pair EOF; CAN interface down), "no state from module" when a module's newest state
//   is older than `timeout` (100 ms) — then the stream request is re-sent every `timeout`, so a
//   power-cycled module streams again —, kFault "module reports an error" while a module's state
//   has the error bit or a CMD_ERROR impulse arrived after its last state, else Ok.
//   write() converts each channel's position_d [rad] to degrees and sends MOVE_POS to the
//   modules whose target moved by more than `deadband_deg` since the last one sent, at most one
//   per module per `min_command_interval` (bus budget: README). Returns read()'s connection
//   status (without receiving).
//   fastStop() sends CMD_FAST_STOP to every module (they stop and latch error 0xD9 until
//   acknowledgeErrors(), off the loop, sends CMD_ACK).
//
// Time: SMP states carry no time stamp; the state is stamped with CLOCK_MONOTONIC [ns] when
// received, and the timeout runs on that clock whatever `now` is passed.
// Not thread-safe: one thread calls read()/write() and the lifecycle.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "drivers/hand.hpp"
#include "drivers/smp/can_transport.hpp"
#include "drivers/smp/smp_protocol.hpp"

namespace hil::drivers {

namespace smp {

/// One channel of an SMP hand: the module's name on this bench and its range.
struct ChannelSpec {
  std::string_view name;
  double position_max_rad{0};  ///< [rad] upper end of the range from the referenced zero
  double current_limit_A{0};   ///< [A] the module's current limit (the bench's model value)
};

/// The SIH on this bench: thumb opposition, thumb flexion, index, middle, ring + little (the
/// order of controllers::sihHandMapping()), each 0 (open) .. 1.5708 rad (closed).
inline constexpr std::size_t kSihChannels = 5;
inline constexpr std::array<ChannelSpec, kSihChannels> kSihChannelSpecs{{
    {"Thumb_Opposition", 1.5708, 0.4},
    {"Thumb_Flexion", 1.5708, 0.4},
    {"Index_Finger", 1.5708, 0.4},
    {"Middle_Finger", 1.5708, 0.4},
    {"Ring_Little", 1.5708, 0.4},
}};
/// Reference runs, one module at a time: the fingers open first, then the thumb flexion, then
/// the opposition, so the thumb never swings across closed fingers.
inline constexpr std::array<std::uint8_t, kSihChannels> kReferenceOrder{2, 3, 4, 1, 0};
/// The state every module streams: position [deg] and current [A] (D-Len 11, two frames).
inline constexpr std::uint8_t kStreamMode = kStatePosition | kStateCurrent;

inline constexpr double kDegPerRad = 57.295779513082320876798154814105;

}  // namespace smp

struct SmpHandConfig {
  std::string uri;  ///< smp+can://INTERFACE?module=ID[...] or smp+unix://PATH?module=ID[...]
  /// >= 0: use this descriptor (one end of smp::makeSocketPair()) instead of opening a CAN_RAW
  /// socket on the URI's interface. The driver owns it from configure() on (closed on
  /// shutdown, or when configure fails).
  int transport_fd{-1};
  TimeNs timeout{100'000'000};               ///< no state from a module -> kDisconnected [ns]
  TimeNs reply_wait{200'000'000};            ///< configure/activate: wait per request [ns]
  int retries{3};                            ///< attempts per request
  TimeNs reference_timeout{10'000'000'000};  ///< per module [ns]
  TimeNs min_command_interval{5'000'000};    ///< MOVE_POS per module at most this often [ns]
  double deadband_deg{0.005};                ///< a target change below this is not sent [deg]
  bool reference_on_configure{true};         ///< false: activate() references
  bool always_reference{false};              ///< reference modules that report referenced too
};

struct SmpCounters {
  std::uint64_t frames_sent{0};
  std::uint64_t frames_received{0};
  std::uint64_t tx_blocked{0};  ///< frames the transport would not take (sent later)
  std::uint64_t bad_size{0};    ///< datagrams that were not 16 bytes (dropped)
  std::uint64_t io_errors{0};
  std::uint64_t states{0};          ///< GET_STATE replies accepted
  std::uint64_t bad_state{0};       ///< GET_STATE replies of the wrong D-Len (dropped)
  std::uint64_t move_replies{0};    ///< MOVE_POS accepted (estimated time)
  std::uint64_t ok_replies{0};      ///< "OK" to ACK / REFERENCE / STOP / FAST_STOP
  std::uint64_t failures{0};        ///< failure replies [command][code]
  std::uint64_t error_impulses{0};  ///< CMD_ERROR on 0x300 + id
  std::uint64_t other_messages{0};  ///< valid messages of no use here (impulses, info)
  std::uint64_t restarts{0};        ///< stream requests re-sent while disconnected
  std::uint8_t last_error_module{0};
  std::uint8_t last_failed_command{0};
  std::uint8_t last_error_code{0};
  smp::ParserCounters parser;
};

class SmpHand final : public Hand {
 public:
  SmpHand(std::string name, SmpHandConfig config);
  ~SmpHand() override;

  [[nodiscard]] std::size_t channelCount() const noexcept override { return smp::kSihChannels; }
  [[nodiscard]] HandChannelInfo channel(std::size_t index) const noexcept override;

  /// Real-time. CMD_FAST_STOP to every module. kDisconnected if the transport is gone.
  [[nodiscard]] Status fastStop() noexcept;
  /// Not real-time. CMD_ACK to every module (answered "OK"); the modules hold where they are and
  /// the next write() re-sends every target. @throws ConfigurationError.
  void acknowledgeErrors();

  [[nodiscard]] const SmpCounters& counters() const noexcept;
  [[nodiscard]] const smp::HandUri& uri() const noexcept { return uri_; }
  /// The newest state of channel `index`'s module.
  [[nodiscard]] const smp::ModuleState& moduleState(std::size_t index) const noexcept {
    return modules_[index < smp::kSihChannels ? index : 0].state;
  }
  /// Targets last sent [deg] (NaN: none since activation or acknowledgement).
  [[nodiscard]] float sentTargetDeg(std::size_t index) const noexcept {
    return modules_[index < smp::kSihChannels ? index : 0].sent_deg;
  }

  static constexpr std::size_t kMaxFramesPerRead = 256;

 protected:
  void onConfigure() override;
  void onActivate() override;
  void onDeactivate() noexcept override {}
  void onShutdown() noexcept override;
  [[nodiscard]] Status doRead(TimeNs now, HandState& state) override;
  [[nodiscard]] Status doWrite(TimeNs now, const HandCommand& command) override;

 private:
  struct Module {
    smp::ModuleState state{};
    bool have_state{false};
    bool error_latched{false};  // CMD_ERROR seen after the newest state
    TimeNs last_state{0};       // CLOCK_MONOTONIC [ns]
    TimeNs last_command{0};     // CLOCK_MONOTONIC of the last MOVE_POS [ns]
    float sent_deg{0};          // NaN: send at the next write
  };

  // Off the loop.
  /// Sends `message` and waits for the module's reply to its command (any message from that
  /// module whose first byte is the command); retries. Throws on timeout or a failure reply.
  smp::Message request(const smp::Message& message, const char* what);
  void sendBlocking(const smp::Message& message);
  void referenceModules();
  void startStreams();
  /// Waits (bounded) until every module's newest state was received at or after `since`.
  void waitFreshStates(const char* what, TimeNs since);
  [[noreturn]] void fail(const std::string& what) const;
  std::string moduleName(std::size_t index) const;
  // Either side.
  bool sendMessage(const smp::Message& message) noexcept;
  void drain(TimeNs t_now) noexcept;
  void accept(const smp::Message& message, TimeNs t_now) noexcept;
  Status connectionStatus(TimeNs t_now) noexcept;
  void resetTargets() noexcept;

  SmpHandConfig config_;
  smp::HandUri uri_;
  TimeNs timeout_{0};
  smp::CanTransport transport_;
  smp::FrameParser parser_{smp::Origin::kModule, 0, 0};
  std::array<Module, smp::kSihChannels> modules_{};
  bool closed_{false};  // the transport reported the peer gone
  bool referenced_{false};
  bool streaming_{false};
  TimeNs last_restart_{0};
  // request(): the reply awaited.
  int awaited_module_{-1};
  std::uint8_t awaited_command_{0};
  bool awaited_found_{false};
  smp::Message awaited_reply_{};
  mutable SmpCounters counters_;
};

}  // namespace hil::drivers
