// The link's datagram layout, version 1: UpMessage and DownMessage written field by field
// (never a struct dump), every integer little-endian, every double IEEE-754 binary64
// little-endian (its bit pattern as a u64, so NaN payloads and signed zeros cross unchanged),
// every bool one byte 0 or 1.
//
// A datagram is a 56-byte header in clear (authenticated as additional data), the payload
// encrypted with XChaCha20-Poly1305 IETF, and the 16-byte Poly1305 tag (udp_crypto.hpp):
//
//   header (56 bytes)
//   off  size  field
//     0     4  magic "HLNK" (0x48 0x4C 0x4E 0x4B)
//     4     1  version: 1 (kWireVersion)
//     5     1  message type: 1 up (UpMessage, operator -> avatar), 2 down (DownMessage)
//     6     1  side: 0 left, 1 right
//     7     1  reserved: 0
//     8    16  session: the sender's random nonce prefix, drawn once when its session starts
//    24     8  u64 packet number: the nonce counter, +1 per datagram the sender seals (both
//              sides share one counter, so no two datagrams of a session share a nonce); it
//              starts at the sender's CLOCK_REALTIME in ns at session start, so a restarted
//              sender continues above everything it sent before (replay window, udp_replay.hpp)
//    32     8  i64 t_tx: the sender's clock when it sent this datagram [ns]
//    40     8  i64 echo_tx: t_tx of the newest datagram the sender accepted from its peer on
//              this side, kNoEcho (INT64_MIN) if none yet [ns, peer's clock]
//    48     8  i64 echo_rx: the sender's clock when it accepted that datagram [ns]
//   The 24-byte nonce is session (16 bytes) followed by the packet number (8 bytes, LE).
//
//   payload, up (UpMessage, 213 bytes)
//     0     4  u32 seq
//     4     8  i64 sent [ns]
//    12   128  f64 X_RH_d[16], column-major [m]
//   140    72  f64 hand.position_d[9] [rad]
//   212     1  bool hand_valid
//
//   payload, down (DownMessage, 159 bytes)
//     0     4  u32 seq
//     4     8  i64 sent [ns]
//    12    48  f64 H_F[6] [N, Nm]
//    60     1  bool wrench_valid
//    61    56  f64 q[7] [rad]
//   117    40  f64 fingers.current[5] [A]
//   157     1  u8 avatar_mode (controllers::AvatarArmMode, carried as is)
//   158     1  bool arm_stopped
//
//   tag (16 bytes) after the ciphertext: an up datagram is 56 + 213 + 16 = 285 bytes, a down
//   datagram 56 + 159 + 16 = 231 bytes. Any other length is malformed.
//
// tests/link_udp_wire_test.cpp checks one datagram's header and payload against bytes written
// out by hand. Everything here is pure (no socket, no clock), allocation-free and noexcept.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>

#include "hil/link/messages.hpp"

namespace hil::link::wire {

inline constexpr std::array<std::uint8_t, 4> kMagic{0x48, 0x4C, 0x4E, 0x4B};  // "HLNK"
inline constexpr std::uint8_t kWireVersion = 1;
inline constexpr std::size_t kHeaderSize = 56;        ///< [bytes]
inline constexpr std::size_t kSessionSize = 16;       ///< [bytes] nonce prefix
inline constexpr std::size_t kTagSize = 16;           ///< [bytes] Poly1305
inline constexpr std::size_t kUpPayloadSize = 213;    ///< [bytes]
inline constexpr std::size_t kDownPayloadSize = 159;  ///< [bytes]
inline constexpr std::size_t kMaxPayloadSize = kUpPayloadSize;
inline constexpr std::size_t kUpDatagramSize = kHeaderSize + kUpPayloadSize + kTagSize;
inline constexpr std::size_t kDownDatagramSize = kHeaderSize + kDownPayloadSize + kTagSize;
inline constexpr std::size_t kMaxDatagramSize = kUpDatagramSize;
inline constexpr std::int64_t kNoEcho = std::numeric_limits<std::int64_t>::min();

enum class MessageType : std::uint8_t { kUp = 1, kDown = 2 };
enum class Side : std::uint8_t { kLeft = 0, kRight = 1 };

using Session = std::array<std::uint8_t, kSessionSize>;

struct Header {
  std::uint8_t version{kWireVersion};
  MessageType type{MessageType::kUp};
  Side side{Side::kLeft};
  Session session{};
  std::uint64_t packet{0};        ///< nonce counter
  std::int64_t t_tx{0};           ///< [ns] sender's clock
  std::int64_t echo_tx{kNoEcho};  ///< [ns] peer's clock
  std::int64_t echo_rx{0};        ///< [ns] sender's clock
};

/// Why a header was refused, in the order they are checked.
enum class HeaderError : std::uint8_t {
  kNone,
  kTruncated,     ///< fewer than 5 bytes, or magic and version right but shorter than the header
  kBadMagic,      ///< not one of ours
  kWrongVersion,  ///< magic right, version not kWireVersion
  kBadField,      ///< unknown type, side > 1 or reserved != 0
};

template <typename Message>
inline constexpr MessageType kTypeOf = MessageType::kUp;
template <>
inline constexpr MessageType kTypeOf<DownMessage> = MessageType::kDown;
template <typename Message>
inline constexpr std::size_t kPayloadSizeOf = kUpPayloadSize;
template <>
inline constexpr std::size_t kPayloadSizeOf<DownMessage> = kDownPayloadSize;
template <typename Message>
inline constexpr std::size_t kDatagramSizeOf = kHeaderSize + kPayloadSizeOf<Message> + kTagSize;

/// The datagram size for a message type (0 for an unknown type).
[[nodiscard]] std::size_t datagramSize(MessageType type) noexcept;

/// Writes the header into out[0, kHeaderSize). `out` must hold kHeaderSize bytes.
void encodeHeader(const Header& h, std::span<std::uint8_t, kHeaderSize> out) noexcept;
/// Parses the header of a datagram of any length (the rest is not looked at).
[[nodiscard]] HeaderError decodeHeader(std::span<const std::uint8_t> datagram, Header& h) noexcept;

/// Payloads: encode writes exactly kPayloadSizeOf<Message> bytes; decode accepts exactly that
/// many and refuses a bool byte other than 0 or 1 (false: `m` is then unspecified).
void encodePayload(const UpMessage& m, std::span<std::uint8_t, kUpPayloadSize> out) noexcept;
void encodePayload(const DownMessage& m, std::span<std::uint8_t, kDownPayloadSize> out) noexcept;
[[nodiscard]] bool decodePayload(std::span<const std::uint8_t> in, UpMessage& m) noexcept;
[[nodiscard]] bool decodePayload(std::span<const std::uint8_t> in, DownMessage& m) noexcept;

}  // namespace hil::link::wire
