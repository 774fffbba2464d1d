// Schunk SVH (9-channel hand) serial protocol: frames, the payload of every command, the
// channel table with its home settings, tick <-> rad conversion, and a byte-stream frame parser.
// Source of the facts: shared/reference/devices.md section 1.
//
// Frame (every integer little-endian):
//   0x4C 0xAA | index u8 | address u8 | length u16 | payload[length] | checksum1 | checksum2
//   address   = command (low nibble) | channel << 4 (high nibble, 0..8)
//   checksum1 = sum of the payload bytes mod 256; checksum2 = XOR of the payload bytes
//   (the header is not covered). The host pads every payload to 64 bytes, so its frames are
//   72 bytes; the parser accepts any length 0..64 (kMaxPayload) and rejects longer ones.
//
// Everything here is pure: no I/O, no clock, no allocation, no exception. Decoders never read
// past the frame they are given and return false when the payload is too short.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

namespace hil::drivers::svh {

inline constexpr std::uint8_t kSync0 = 0x4C;
inline constexpr std::uint8_t kSync1 = 0xAA;
inline constexpr std::size_t kHeaderSize = 6;   ///< sync(2) index address length(2) [bytes]
inline constexpr std::size_t kTrailerSize = 2;  ///< checksum1 checksum2 [bytes]
inline constexpr std::size_t kMaxPayload = 64;  ///< [bytes]; also the host's padded size
inline constexpr std::size_t kFrameSize = kHeaderSize + kMaxPayload + kTrailerSize;  ///< 72
inline constexpr std::size_t kChannels = 9;
/// Wire time of one 72-byte frame at 921600 baud 8N1 (10 bits a byte): 781.25 us; the SVH
/// library's sender sleeps 782 us per frame [ns].
inline constexpr std::int64_t kFrameWireTimeNs = 782'000;

/// Command codes (the address' low nibble).
enum class Command : std::uint8_t {
  kGetFeedback = 0x00,          ///< one channel; reply: i32 position ticks, i16 current mA
  kSetTarget = 0x01,            ///< one channel: i32 target ticks; reply as kGetFeedback
  kGetFeedbackAll = 0x02,       ///< reply: 9 x i32 position ticks, 9 x i16 current mA
  kSetTargetAll = 0x03,         ///< 9 x i32 target ticks; reply as kGetFeedbackAll
  kGetPositionSettings = 0x04,  ///< one channel; reply: PositionSettings
  kSetPositionSettings = 0x05,  ///< one channel: PositionSettings (echoed)
  kGetCurrentSettings = 0x06,   ///< one channel; reply: CurrentSettings
  kSetCurrentSettings = 0x07,   ///< one channel: CurrentSettings (echoed)
  kGetControllerState = 0x08,   ///< reply: ControllerState
  kSetControllerState = 0x09,   ///< ControllerState (echoed)
  kGetEncoderScalings = 0x0A,   ///< reply: EncoderScalings
  kSetEncoderScalings = 0x0B,   ///< EncoderScalings (echoed)
  kGetFirmwareInfo = 0x0C,      ///< reply: FirmwareInfo
};
[[nodiscard]] bool isKnownCommand(std::uint8_t code) noexcept;
[[nodiscard]] std::string_view toString(Command command) noexcept;

[[nodiscard]] constexpr std::uint8_t makeAddress(Command command, std::uint8_t channel) noexcept {
  return static_cast<std::uint8_t>((static_cast<unsigned>(command) & 0x0Fu) |
                                   ((channel & 0x0Fu) << 4));
}
[[nodiscard]] constexpr std::uint8_t commandCode(std::uint8_t address) noexcept {
  return address & 0x0Fu;
}
[[nodiscard]] constexpr std::uint8_t channelOf(std::uint8_t address) noexcept {
  return static_cast<std::uint8_t>(address >> 4);
}

/// One frame. `length` is the payload length on the wire (0..64); bytes of `payload` past it
/// are zero after decoding.
struct Frame {
  std::uint8_t index{0};    ///< packet counter; the hand echoes it
  std::uint8_t address{0};  ///< command | channel << 4
  std::uint16_t length{0};  ///< [bytes] of payload
  std::array<std::uint8_t, kMaxPayload> payload{};

  [[nodiscard]] std::uint8_t command() const noexcept { return commandCode(address); }
  [[nodiscard]] std::uint8_t channel() const noexcept { return channelOf(address); }
};

/// checksum1 = sum mod 256, checksum2 = XOR, over `payload`.
struct Checksums {
  std::uint8_t sum{0};
  std::uint8_t x_or{0};
};
[[nodiscard]] Checksums checksums(std::span<const std::uint8_t> payload) noexcept;

/// Writes the frame's kHeaderSize + length + kTrailerSize bytes into `out`; returns that size,
/// or 0 when `out` is too small or length > kMaxPayload (nothing written then).
[[nodiscard]] std::size_t encodeFrame(const Frame& frame, std::span<std::uint8_t> out) noexcept;

// ---------------------------------------------------------------------------------------------
// Payloads. Each encodeX fills a frame (address, index, payload, length = kMaxPayload: the
// host's padding); each decodeX returns false when the frame's payload is shorter than X.

struct Feedback {                  // kGetFeedback / kSetTarget reply
  std::int32_t position_ticks{0};  ///< encoder [ticks]
  std::int16_t current_mA{0};      ///< motor current [mA]
};
struct FeedbackAll {                                     // kGetFeedbackAll / kSetTargetAll reply
  std::array<std::int32_t, kChannels> position_ticks{};  ///< [ticks]
  std::array<std::int16_t, kChannels> current_mA{};      ///< [mA]
};
/// Position controller (per channel): w = position [ticks], i = output (current set point).
struct PositionSettings {
  float wmn{0}, wmx{0};  ///< position range [ticks]
  float dwmx{0};         ///< largest set-point step per cycle (speed) [ticks per dt]
  float ky{0};           ///< output scaling
  float dt{0};           ///< cycle [s]
  float imn{0}, imx{0};  ///< output (current) range [mA]
  float kp{0}, ki{0}, kd{0};
};
/// Current controller (per channel).
struct CurrentSettings {
  float wmn{0}, wmx{0};  ///< current range [mA]
  float ky{0};
  float dt{0};           ///< cycle [s]
  float imn{0}, imx{0};  ///< integrator range
  float kp{0}, ki{0};
  float umn{0}, umx{0};  ///< PWM duty range
};
struct ControllerState {
  std::uint16_t pwm_fault{0};   ///< write 0x001F to clear
  std::uint16_t pwm_otw{0};     ///< over-temperature warning; write 0x001F to clear
  std::uint16_t pwm_reset{0};   ///< bit 9: 12 V DC-DC converter; bits 0..8 channels
  std::uint16_t pwm_active{0};  ///< as pwm_reset
  std::uint16_t pos_ctrl{0};    ///< 1 = position controllers on
  std::uint16_t cur_ctrl{0};    ///< 1 = current controllers on
  friend bool operator==(const ControllerState&, const ControllerState&) = default;
};
inline constexpr std::uint16_t kClearFaults = 0x001F;
inline constexpr std::uint16_t kDcDcBit = 0x0200;
inline constexpr std::uint16_t kAllChannelsMask = 0x01FF;
struct EncoderScalings {
  std::array<std::uint32_t, kChannels> scaling{1, 1, 1, 1, 1, 1, 1, 1, 1};
};
struct FirmwareInfo {
  std::array<char, 4> svh{'s', 'v', 'h', '\0'};
  std::uint16_t version_major{0};
  std::uint16_t version_minor{0};
  std::array<char, 48> text{};
};

inline constexpr std::size_t kFeedbackSize = 6;
inline constexpr std::size_t kFeedbackAllSize = kChannels * 4 + kChannels * 2;  // 54
inline constexpr std::size_t kTargetAllSize = kChannels * 4;                    // 36
inline constexpr std::size_t kSettingsSize = 10 * 4;                            // 40
inline constexpr std::size_t kControllerStateSize = 6 * 2;                      // 12
inline constexpr std::size_t kEncoderScalingsSize = kChannels * 4;              // 36
inline constexpr std::size_t kFirmwareInfoSize = 4 + 2 + 2 + 48;                // 56

/// A request with an empty (zero-padded) payload: the GET commands.
[[nodiscard]] Frame makeRequest(std::uint8_t index, Command command,
                                std::uint8_t channel = 0) noexcept;

[[nodiscard]] Frame encodeTarget(std::uint8_t index, std::uint8_t channel,
                                 std::int32_t target_ticks) noexcept;
[[nodiscard]] bool decodeTarget(const Frame& frame, std::int32_t& target_ticks) noexcept;
[[nodiscard]] Frame encodeTargetAll(std::uint8_t index,
                                    const std::array<std::int32_t, kChannels>& ticks) noexcept;
[[nodiscard]] bool decodeTargetAll(const Frame& frame,
                                   std::array<std::int32_t, kChannels>& ticks) noexcept;
/// `command` is kGetFeedback or kSetTarget (the reply echoes the request's address).
[[nodiscard]] Frame encodeFeedback(std::uint8_t index, Command command, std::uint8_t channel,
                                   const Feedback& feedback) noexcept;
[[nodiscard]] bool decodeFeedback(const Frame& frame, Feedback& feedback) noexcept;
/// `command` is kGetFeedbackAll or kSetTargetAll.
[[nodiscard]] Frame encodeFeedbackAll(std::uint8_t index, Command command,
                                      const FeedbackAll& feedback) noexcept;
[[nodiscard]] bool decodeFeedbackAll(const Frame& frame, FeedbackAll& feedback) noexcept;
/// `command` is kGetPositionSettings (reply) or kSetPositionSettings.
[[nodiscard]] Frame encodePositionSettings(std::uint8_t index, Command command,
                                           std::uint8_t channel,
                                           const PositionSettings& settings) noexcept;
[[nodiscard]] bool decodePositionSettings(const Frame& frame, PositionSettings& settings) noexcept;
[[nodiscard]] Frame encodeCurrentSettings(std::uint8_t index, Command command, std::uint8_t channel,
                                          const CurrentSettings& settings) noexcept;
[[nodiscard]] bool decodeCurrentSettings(const Frame& frame, CurrentSettings& settings) noexcept;
[[nodiscard]] Frame encodeControllerState(std::uint8_t index, Command command,
                                          const ControllerState& state) noexcept;
[[nodiscard]] bool decodeControllerState(const Frame& frame, ControllerState& state) noexcept;
[[nodiscard]] Frame encodeEncoderScalings(std::uint8_t index, Command command,
                                          const EncoderScalings& scalings) noexcept;
[[nodiscard]] bool decodeEncoderScalings(const Frame& frame, EncoderScalings& scalings) noexcept;
[[nodiscard]] Frame encodeFirmwareInfo(std::uint8_t index, const FirmwareInfo& info) noexcept;
[[nodiscard]] bool decodeFirmwareInfo(const Frame& frame, FirmwareInfo& info) noexcept;

// ---------------------------------------------------------------------------------------------
// Byte-stream parser.

struct ParserCounters {
  std::uint64_t frames{0};         ///< valid frames delivered
  std::uint64_t garbage_bytes{0};  ///< bytes skipped while searching for the sync pair
  std::uint64_t bad_length{0};     ///< headers with a length > kMaxPayload (dropped)
  std::uint64_t bad_checksum{0};   ///< frames whose checksums do not match (dropped)
};

/// Accepts the byte stream in pieces of any size and delivers each valid frame. After a bad
/// length or checksum it drops only the first sync byte and searches again from the next byte,
/// so a real frame that starts inside rejected bytes is still found. Fixed storage (one frame),
/// no allocation, no exception; every byte is looked at a bounded number of times (< kFrameSize).
class StreamParser {
 public:
  /// Feeds one byte; returns true when it completes a valid frame, which is then in `out`.
  [[nodiscard]] bool push(std::uint8_t byte, Frame& out) noexcept;

  /// Feeds `bytes` and calls on_frame(const Frame&) for every valid frame completed.
  template <typename OnFrame>
  void feed(std::span<const std::uint8_t> bytes, OnFrame&& on_frame) {
    for (const std::uint8_t b : bytes) {
      if (push(b, frame_)) on_frame(static_cast<const Frame&>(frame_));
    }
  }

  /// Forgets a partial frame (e.g. after reopening the port). Counters are kept.
  void reset() noexcept { size_ = 0; }
  [[nodiscard]] const ParserCounters& counters() const noexcept { return counters_; }
  /// Bytes held of a frame not yet complete.
  [[nodiscard]] std::size_t pending() const noexcept { return size_; }

 private:
  bool scan(Frame& out) noexcept;
  void drop(std::size_t n) noexcept;

  std::array<std::uint8_t, kFrameSize> buffer_{};
  std::size_t size_{0};
  Frame frame_{};
  ParserCounters counters_{};
};

// ---------------------------------------------------------------------------------------------
// Channels, home settings and units (devices.md section 1; SVHFingerManager's defaults).

/// Home settings of one channel, in encoder ticks relative to the hard stop found by homing.
struct HomeSettings {
  int direction{1};             ///< +1 / -1: homing drives toward direction * 1e6 ticks
  std::int32_t min_offset{0};   ///< soft limit min = hard stop + min_offset [ticks]
  std::int32_t max_offset{0};   ///< soft limit max = hard stop + max_offset [ticks]
  std::int32_t idle_offset{0};  ///< idle position = hard stop + idle_offset [ticks]
  double range_rad{0};          ///< [rad] travel between the soft limits
  double reset_factor{0.75};    ///< hard stop when |current| > reset_factor * limit
};

struct ChannelSpec {
  std::string_view name;          ///< SVH driver's channel name (joint = {Left,Right}_Hand_<name>)
  std::int32_t current_limit_mA;  ///< [mA] magnitude of the default current limit
  HomeSettings home;
  double position_max_rad;  ///< [rad] URDF upper limit (the lower limit is 0)
};

/// Channel order of the protocol (index = channel number in the address and the arrays).
inline constexpr std::array<ChannelSpec, kChannels> kChannelSpecs{{
    {"Thumb_Flexion", 500, {+1, -175'000, -5'000, -15'000, 0.97, 0.75}, 0.9704},
    {"Thumb_Opposition", 500, {+1, -150'000, -5'000, -15'000, 0.99, 0.75}, 0.9879},
    {"Index_Finger_Distal", 300, {+1, -47'000, -2'000, -8'000, 1.33, 0.75}, 1.334},
    {"Index_Finger_Proximal", 350, {-1, 2'000, 42'000, 8'000, 0.8, 0.75}, 0.79849},
    {"Middle_Finger_Distal", 300, {+1, -47'000, -2'000, -8'000, 1.33, 0.75}, 1.334},
    {"Middle_Finger_Proximal", 350, {-1, 2'000, 42'000, 8'000, 0.8, 0.75}, 0.79849},
    {"Ring_Finger", 300, {+1, -47'000, -2'000, -8'000, 0.98, 0.75}, 0.98175},
    {"Pinky", 300, {+1, -47'000, -2'000, -8'000, 0.98, 0.75}, 0.98175},
    {"Finger_Spread", 500, {+1, -47'000, -2'000, -25'000, 0.58, 0.4}, 0.5829},
}};

/// Homing order (SVHFingerManager): index prox., middle prox., thumb opp., thumb flex., spread,
/// middle distal, index distal, ring, pinky.
inline constexpr std::array<std::uint8_t, kChannels> kHomingOrder{3, 5, 1, 0, 8, 4, 2, 6, 7};

/// A homed channel's soft limits in encoder ticks.
struct SoftLimits {
  std::int32_t min_ticks{0};
  std::int32_t max_ticks{0};
  std::int32_t idle_ticks{0};
};
/// Soft limits from the hard stop's encoder position.
[[nodiscard]] SoftLimits softLimitsFrom(std::int32_t hard_stop_ticks,
                                        const HomeSettings& home) noexcept;

/// ticks2rad = range_rad / (max_offset - min_offset) * (-direction) [rad/tick].
[[nodiscard]] double ticksToRadFactor(const HomeSettings& home) noexcept;
/// The soft limit nearer the hard stop: 0 rad (open). direction +1: max; -1: min [ticks].
[[nodiscard]] std::int32_t zeroTicks(const SoftLimits& limits, const HomeSettings& home) noexcept;
/// Angle from the soft stop [rad]: (ticks - zero) * ticks2rad, clamped >= 0.
[[nodiscard]] double ticksToRad(std::int32_t ticks, const SoftLimits& limits,
                                const HomeSettings& home) noexcept;
/// Encoder ticks for `rad`, rounded to nearest and saturated to [min_ticks, max_ticks] (a NaN
/// gives the zero position).
[[nodiscard]] std::int32_t radToTicks(double rad, const SoftLimits& limits,
                                      const HomeSettings& home) noexcept;

}  // namespace hil::drivers::svh
