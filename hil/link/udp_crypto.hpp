// Authenticated encryption of link datagrams: libsodium's XChaCha20-Poly1305 IETF with a
// pre-shared 32-byte key. The 24-byte nonce is the sender's session (16 random bytes drawn when
// the session starts) followed by its packet number (u64 little-endian, +1 per datagram), both
// carried in the clear header (udp_wire.hpp), which is the additional data: a header changed
// in flight fails the tag like a changed payload.
//
// Why this nonce never repeats: within a session the counter does not (2^64 datagrams); across
// sessions, sharing the key, two sessions share a prefix with probability about
// sessions^2 / 2^129. XChaCha's 192-bit nonce is what makes a random prefix this long possible.
//
// seal() and open() are noexcept and allocation-free (libsodium works in the caller's buffers).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "hil/link/udp_wire.hpp"

namespace hil::link {

inline constexpr std::size_t kKeySize = 32;  ///< [bytes]

/// A pre-shared key (udp_key.hpp reads and writes key files). Wiped when destroyed.
class Key {
 public:
  Key() noexcept = default;
  explicit Key(const std::array<std::uint8_t, kKeySize>& bytes) noexcept : bytes_(bytes) {}
  Key(const Key&) noexcept = default;
  Key& operator=(const Key&) noexcept = default;
  ~Key();
  [[nodiscard]] const std::array<std::uint8_t, kKeySize>& bytes() const noexcept { return bytes_; }
  /// 32 fresh random bytes (libsodium's randombytes_buf).
  [[nodiscard]] static Key random() noexcept;

 private:
  std::array<std::uint8_t, kKeySize> bytes_{};
};

/// libsodium's initialisation, once per process; false if it failed (no entropy source). Every
/// function here calls it; the endpoint refuses to start without it.
[[nodiscard]] bool cryptoReady() noexcept;

/// The sending half: one session, its nonce counter.
class Sealer {
 public:
  /// A new session: a random prefix, the counter starting at CLOCK_REALTIME in ns, so that a
  /// sender restarted with the same key continues above the packet numbers it used before.
  explicit Sealer(const Key& key) noexcept;
  /// A session with a given prefix and first packet number (tests, the fuzz target).
  Sealer(const Key& key, const wire::Session& session, std::uint64_t first_packet) noexcept;

  /// Fills in h.session and h.packet (the next number), writes header, ciphertext and tag into
  /// `out` and returns the datagram's size: kHeaderSize + payload.size() + kTagSize, or 0 if
  /// `out` is too small or the payload larger than kMaxPayloadSize.
  std::size_t seal(wire::Header& h, std::span<const std::uint8_t> payload,
                   std::span<std::uint8_t> out) noexcept;

  [[nodiscard]] const wire::Session& session() const noexcept { return session_; }
  [[nodiscard]] std::uint64_t nextPacket() const noexcept { return next_; }

 private:
  Key key_;
  wire::Session session_{};
  std::uint64_t next_{0};
};

/// The 24-byte nonce of a header: session, then packet number little-endian.
[[nodiscard]] std::array<std::uint8_t, 24> nonceOf(const wire::Header& h) noexcept;

/// Checks the tag of `datagram` (whose header `h` has been decoded from its first kHeaderSize
/// bytes) and decrypts the payload into `plaintext`. Returns the payload size, or -1 if the tag
/// is wrong (forged, wrong key, changed in flight), the datagram is shorter than header + tag,
/// or `plaintext` is too small.
[[nodiscard]] std::ptrdiff_t open(const Key& key, const wire::Header& h,
                                  std::span<const std::uint8_t> datagram,
                                  std::span<std::uint8_t> plaintext) noexcept;

/// Why a received datagram was refused, as the endpoint counts it (udp_endpoint.hpp).
enum class Refusal : std::uint8_t {
  kNone,
  kTruncated,     ///< shorter than its type's size (or than magic and version)
  kOversized,     ///< longer than its type's size
  kMalformed,     ///< bad magic, type, side, reserved byte, or a payload byte (after the tag)
  kWrongVersion,  ///< our magic, another version
  kBadTag,        ///< authentication failed
};

/// The whole receive-side decoding of one datagram expecting message type Rx: header, length,
/// tag (header as additional data), payload. `bytes` is what was read (at most the buffer),
/// `size` the datagram's real length (recvfrom with MSG_TRUNC), `plaintext` scratch of at
/// least kMaxPayloadSize bytes. On kNone, `h` and `m` hold the datagram. Pure, noexcept,
/// allocation-free (the fuzz target's entry point).
[[nodiscard]] Refusal openDatagram(const Key& key, std::span<const std::uint8_t> bytes,
                                   std::size_t size, std::span<std::uint8_t> plaintext,
                                   wire::Header& h, UpMessage& m) noexcept;
[[nodiscard]] Refusal openDatagram(const Key& key, std::span<const std::uint8_t> bytes,
                                   std::size_t size, std::span<std::uint8_t> plaintext,
                                   wire::Header& h, DownMessage& m) noexcept;

}  // namespace hil::link
