// Schunk Motion Protocol (SMP) over CAN: identifiers, messages, fragmentation, the commands the
// bench uses and their replies, the reassembling frame parser, and the SMP hand URI.
// Source of the facts: shared/reference/devices.md section 1 ("SMP") and section 5 (SocketCAN);
// what no source confirmed is listed in drivers/smp/README.md ("Unverified").
//
// Identifiers (11-bit, standard frames): bits 0..7 module id, bit 8 "is a module id" (set),
// bit 9 "sent by the module", bit 10 "normal message" (clear: diagnosis). Hence
//   host -> module 0x500 + id,  module -> host 0x700 + id,  module diagnosis/error 0x300 + id.
//
// A message is D-Len bytes: the command byte, then its parameters (little-endian; floats are
// IEEE-754 binary32). On the bus:
//   D-Len <= 7:  one frame, len = D-Len + 1:  data = [D-Len][command][parameters...]
//   D-Len >  7:  fragments of len <= 8:       data = [remaining][0x84|0x85|0x86][<= 6 bytes]
//                0x84 START carries the first 6 bytes (remaining = D-Len), 0x85 MIDDLE the next
//                6 (remaining = bytes not yet sent, > 6), 0x86 END the last 1..6
//                (remaining = exactly the bytes it carries).
//
// Everything here is pure: no I/O, no clock, no allocation (except parseUri), no exception.
// Decoders never read past the message and return false on a length or command mismatch.
#pragma once

#include <linux/can.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

namespace hil::drivers::smp {

inline constexpr canid_t kHostToModuleBase = 0x500;    ///< host -> module: 0x500 + id
inline constexpr canid_t kModuleToHostBase = 0x700;    ///< module -> host: 0x700 + id
inline constexpr canid_t kDiagnosisBase = 0x300;       ///< module error / diagnosis: 0x300 + id
inline constexpr std::size_t kMaxSingleFrameDLen = 7;  ///< larger messages are fragmented
inline constexpr std::size_t kFragmentPayload = 6;     ///< message bytes per fragment
/// Longest message this implementation reassembles [bytes]. The D-Len byte allows 255; the
/// commands the bench uses need at most 15 (GET_STATE with all three values), so a buffer of
/// 64 per module bounds memory; a longer message is counted (`too_long`) and dropped.
inline constexpr std::size_t kMaxDLen = 64;
/// Frames one kMaxDLen message takes: 1 START + 9 MIDDLE + 1 END (64 = 6 + 9*6 + 4).
inline constexpr std::size_t kMaxFrames = (kMaxDLen + kFragmentPayload - 1) / kFragmentPayload;
/// Modules one parser tracks (a hand has one per channel; the SIH 5, the SVH would have 9).
inline constexpr std::size_t kMaxModules = 16;

/// Command codes (data byte after D-Len).
enum class Command : std::uint8_t {
  kGetConfig = 0x80,
  kSetConfig = 0x81,
  kFragStart = 0x84,
  kFragMiddle = 0x85,
  kFragEnd = 0x86,
  kError = 0x88,  ///< module -> host, impulse: [0x88][error code]
  kWarning = 0x89,
  kInfo = 0x8A,
  kAck = 0x8B,          ///< host -> module: acknowledge (clear) an error; reply "OK"
  kFastStop = 0x90,     ///< emergency stop; the module enters error 0xD9 until acknowledged
  kStop = 0x91,         ///< stop the motion (ramp down), reply "OK"
  kReference = 0x92,    ///< start the reference (homing) run, reply "OK"
  kMoveBlocked = 0x93,  ///< module -> host, impulse
  kPosReached = 0x94,   ///< module -> host, impulse: [0x94][f32 position]
  kGetState = 0x95,     ///< [f32 period s][u8 mode]; reply [values per mode][state][error]
  kMovePos = 0xB0,      ///< [f32 position]; reply [f32 estimated time s] (or failure)
  kMovePosTime = 0xB1,
  kMoveCur = 0xB3,
  kMoveVel = 0xB5,
  kMovePosRel = 0xB8,
  kReboot = 0xE0,
};
[[nodiscard]] std::string_view toString(Command command) noexcept;

/// Error and info codes carried by failure replies and CMD_ERROR impulses (the values several
/// SMP client libraries agree on; see README).
enum class ErrorCode : std::uint8_t {
  kNone = 0x00,
  kUnknownCommand = 0x04,  ///< INFO_UNKNOWN_COMMAND
  kNotReferenced = 0x06,   ///< INFO_NOT_REFERENCED: a move before the reference run
  kMessageLength = 0x1D,   ///< INFO_MESSAGE_LENGTH: D-Len does not fit the command
  kWrongParameter = 0x1E,  ///< INFO_WRONG_PARAMETER (e.g. a NaN target)
  kSoftLow = 0xD5,         ///< ERROR_SOFT_LOW: target below the software limit
  kSoftHigh = 0xD6,        ///< ERROR_SOFT_HIGH: target above the software limit
  kFastStop = 0xD9,        ///< ERROR_FAST_STOP (ERROR_EMERGENCY_STOP)
  kTow = 0xDA,             ///< ERROR_TOW: following error
  kFragmentation = 0xDC,   ///< ERROR_FRAGMENTATION: a fragmented message arrived broken
  kCurrent = 0xDE,         ///< ERROR_CURRENT: over-current
};
[[nodiscard]] std::string_view toString(ErrorCode code) noexcept;

/// GET_STATE mode bits: which values the reply carries, in this order.
inline constexpr std::uint8_t kStatePosition = 0x01;  ///< f32 position [deg]
inline constexpr std::uint8_t kStateVelocity = 0x02;  ///< f32 velocity [deg/s]
inline constexpr std::uint8_t kStateCurrent = 0x04;   ///< f32 motor current [A]

/// Bits of the state byte of a GET_STATE reply.
inline constexpr std::uint8_t kFlagReferenced = 0x01;
inline constexpr std::uint8_t kFlagMoving = 0x02;
inline constexpr std::uint8_t kFlagProgramMode = 0x04;
inline constexpr std::uint8_t kFlagWarning = 0x08;
inline constexpr std::uint8_t kFlagError = 0x10;
inline constexpr std::uint8_t kFlagBrake = 0x20;
inline constexpr std::uint8_t kFlagMoveBlocked = 0x40;
inline constexpr std::uint8_t kFlagPosReached = 0x80;

/// Who sent a message, from its identifier.
enum class Origin : std::uint8_t {
  kHost,       ///< 0x500 + id
  kModule,     ///< 0x700 + id
  kDiagnosis,  ///< 0x300 + id
};

/// One SMP message (already reassembled, or to be sent). body[0] is the command.
struct Message {
  std::uint8_t module{0};  ///< module id 0..255
  Origin origin{Origin::kHost};
  std::uint8_t d_len{0};                      ///< [bytes] of body in use (1..kMaxDLen)
  std::array<std::uint8_t, kMaxDLen> body{};  ///< command + parameters; zero past d_len

  [[nodiscard]] std::uint8_t command() const noexcept { return d_len > 0 ? body[0] : 0; }
};

[[nodiscard]] constexpr canid_t canIdOf(Origin origin, std::uint8_t module) noexcept {
  const canid_t base = origin == Origin::kHost     ? kHostToModuleBase
                       : origin == Origin::kModule ? kModuleToHostBase
                                                   : kDiagnosisBase;
  return base + module;
}

/// Splits a message into frames (one, or START/MIDDLE.../END). Returns the number written, or
/// 0 when d_len is 0 or > kMaxDLen or `out` is too small (nothing meaningful written then).
[[nodiscard]] std::size_t encodeMessage(const Message& message, std::span<can_frame> out) noexcept;
/// Frames a message of this D-Len takes (0 for an invalid D-Len).
[[nodiscard]] std::size_t framesFor(std::size_t d_len) noexcept;

// ---------------------------------------------------------------------------------------------
// Reassembling parser. Frames that are not SMP messages from the expected origin and modules,
// or break the format, are counted and dropped; a broken fragment sequence discards the
// partial message. Every frame fed is counted exactly once in `frames` and, unless it became
// (part of) a message, in exactly one rejection counter.

struct ParserCounters {
  std::uint64_t frames{0};            ///< frames fed
  std::uint64_t messages{0};          ///< complete messages delivered
  std::uint64_t fragments{0};         ///< frames accepted as part of a fragmented message
  std::uint64_t foreign_id{0};        ///< identifier of another origin or module (dropped)
  std::uint64_t bad_frame{0};         ///< EFF/RTR/ERR flag, or len > 8 (dropped)
  std::uint64_t bad_length{0};        ///< len 0, D-Len 0, or D-Len + 1 != len (dropped)
  std::uint64_t too_long{0};          ///< fragmented D-Len > kMaxDLen (dropped)
  std::uint64_t fragment_orphan{0};   ///< MIDDLE/END without a START in progress (dropped)
  std::uint64_t fragment_broken{0};   ///< remaining count or size off: partial message dropped
  std::uint64_t fragment_aborted{0};  ///< a START replaced an unfinished message (counted
                                      ///< besides the new START, which is accepted)
};

/// What feed() made of one frame.
enum class FeedResult : std::uint8_t {
  kMessage,   ///< `out` holds a complete message
  kFragment,  ///< accepted, message not complete yet
  kDropped,   ///< rejected (see the counters)
};

class FrameParser {
 public:
  /// Accepts messages of `origin` (kHost for a module's side; kModule, which also takes
  /// kDiagnosis, for the host's side) from modules first_module .. first_module + count - 1
  /// (count clamped to kMaxModules and to the id range).
  FrameParser(Origin origin, std::uint8_t first_module, std::size_t count) noexcept;

  /// Real-time. Feeds one frame; on kMessage, `out` is the message.
  [[nodiscard]] FeedResult feed(const can_frame& frame, Message& out) noexcept;
  [[nodiscard]] const ParserCounters& counters() const noexcept { return counters_; }
  /// Drops every partial message (not the counters).
  void reset() noexcept;

 private:
  struct Partial {
    bool active{false};
    std::uint8_t d_len{0};     // total
    std::uint8_t received{0};  // so far
    std::array<std::uint8_t, kMaxDLen> body{};
  };
  FeedResult fragment(std::size_t slot, Origin origin, std::uint8_t module, const can_frame& f,
                      Message& out) noexcept;

  Origin origin_;
  std::uint8_t first_;
  std::size_t count_;
  std::array<Partial, kMaxModules> partial_{};
  ParserCounters counters_;
};

// ---------------------------------------------------------------------------------------------
// Messages the bench sends and receives. makeX builds a message; decodeX returns false when the
// message is not exactly X (command and D-Len), leaving the outputs unchanged.

/// Host: a command without parameters (ACK, FAST_STOP, STOP, REFERENCE, REBOOT).
[[nodiscard]] Message makeCommand(std::uint8_t module, Command command) noexcept;
/// Host: MOVE_POS to `position_deg` [deg]. D-Len 5.
[[nodiscard]] Message makeMovePos(std::uint8_t module, float position_deg) noexcept;
/// Host: GET_STATE; period_s 0 = one reply, > 0 = the module sends the state every period [s].
/// D-Len 6.
[[nodiscard]] Message makeGetState(std::uint8_t module, float period_s, std::uint8_t mode) noexcept;

/// Module: "OK" to `command`: [command]['O']['K'], D-Len 3.
[[nodiscard]] Message makeOk(std::uint8_t module, Command command) noexcept;
/// Module: failure of `command`: [command][error code], D-Len 2.
[[nodiscard]] Message makeFailure(std::uint8_t module, std::uint8_t command,
                                  ErrorCode code) noexcept;
/// Module, on 0x300 + id: the CMD_ERROR impulse [0x88][code], D-Len 2.
[[nodiscard]] Message makeErrorImpulse(std::uint8_t module, ErrorCode code) noexcept;
/// Module: MOVE_POS accepted, estimated time to the target [s]. D-Len 5.
[[nodiscard]] Message makeMovePosReply(std::uint8_t module, float time_s) noexcept;

/// A module's state (GET_STATE reply). Values absent from the mode stay 0.
struct ModuleState {
  float position_deg{0};    ///< [deg]
  float velocity_deg_s{0};  ///< [deg/s]
  float current_A{0};       ///< [A]
  std::uint8_t flags{0};    ///< kFlag* bits
  std::uint8_t error{0};    ///< ErrorCode in force (0 = none)
};
/// Module: the GET_STATE reply for `mode`: D-Len 1 + 4 * (values in mode) + 2.
[[nodiscard]] Message makeState(std::uint8_t module, std::uint8_t mode,
                                const ModuleState& state) noexcept;
/// D-Len of a GET_STATE reply for `mode` (bits above 0x07 ignored).
[[nodiscard]] std::size_t stateDLen(std::uint8_t mode) noexcept;

[[nodiscard]] bool decodeMovePos(const Message& m, float& position_deg) noexcept;
[[nodiscard]] bool decodeGetState(const Message& m, float& period_s, std::uint8_t& mode) noexcept;
[[nodiscard]] bool isOk(const Message& m, Command command) noexcept;
/// A failure reply ([command][code], D-Len 2, command != CMD_ERROR) or the CMD_ERROR impulse
/// (command == kError).
[[nodiscard]] bool decodeFailure(const Message& m, std::uint8_t& command,
                                 std::uint8_t& code) noexcept;
[[nodiscard]] bool decodeMovePosReply(const Message& m, float& time_s) noexcept;
[[nodiscard]] bool decodeState(const Message& m, std::uint8_t mode, ModuleState& state) noexcept;

// ---------------------------------------------------------------------------------------------
// Hand URI, over one of two transports that carry the same CAN frames (can_transport.hpp):
//   smp+can://INTERFACE?module=ID[&period_ms=P][&timeout_ms=T]   a SocketCAN bus
//   smp+unix://PATH?module=ID[&period_ms=P][&timeout_ms=T]       a Unix SOCK_SEQPACKET socket
//                                                                bound at PATH (`hil emulate`)
//   INTERFACE  a SocketCAN interface name (1..15 characters: letters, digits, '_', '-', '.')
//   PATH       an absolute path (three slashes: smp+unix:///tmp/sih.sock), at most 107 bytes
//              (sockaddr_un's sun_path)
//   module     id of the module driving channel 0 (1..255, required); channel i is module
//              ID + i, so ID + channels - 1 must be <= 255
//   period_ms  state period the modules are asked to stream at [ms], 1..1000 (default 10)
//   timeout_ms no-state timeout [ms], 1..60000 (default: the driver's, 100 ms)

/// Longest socket path smp+unix:// takes [bytes]: sockaddr_un's sun_path less its terminator.
inline constexpr std::size_t kMaxSocketPath = 107;

struct HandUri {
  enum class Transport : std::uint8_t { kCan, kUnix };
  Transport transport{Transport::kCan};
  std::string interface;    ///< kCan: the SocketCAN interface
  std::string socket_path;  ///< kUnix: the socket's path
  std::uint8_t first_module{0};
  std::uint32_t period_ms{10};
  std::uint32_t timeout_ms{0};  ///< 0: not given
};
struct HandUriParse {
  bool ok{false};
  std::string error;  ///< why parsing failed
  HandUri uri;
};
/// Parses a hand URI for a hand of `channels` channels. Never throws except std::bad_alloc.
[[nodiscard]] HandUriParse parseHandUri(std::string_view uri, std::size_t channels);

}  // namespace hil::drivers::smp
