#include "hil/link/udp_crypto.hpp"

#include <sodium.h>
#include <time.h>

static_assert(crypto_aead_xchacha20poly1305_ietf_KEYBYTES == hil::link::kKeySize);
static_assert(crypto_aead_xchacha20poly1305_ietf_NPUBBYTES ==
              hil::link::wire::kSessionSize + sizeof(std::uint64_t));
static_assert(crypto_aead_xchacha20poly1305_ietf_ABYTES == hil::link::wire::kTagSize);

namespace hil::link {

Key::~Key() { sodium_memzero(bytes_.data(), bytes_.size()); }

bool cryptoReady() noexcept {
  // sodium_init is thread-safe and returns 1 when already initialised.
  static const bool ready = sodium_init() >= 0;
  return ready;
}

Key Key::random() noexcept {
  std::array<std::uint8_t, kKeySize> b{};
  if (cryptoReady()) randombytes_buf(b.data(), b.size());
  Key k(b);
  sodium_memzero(b.data(), b.size());
  return k;
}

Sealer::Sealer(const Key& key) noexcept : key_(key) {
  if (cryptoReady()) randombytes_buf(session_.data(), session_.size());
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  next_ = static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000'000ULL +
          static_cast<std::uint64_t>(ts.tv_nsec);
}

Sealer::Sealer(const Key& key, const wire::Session& session, std::uint64_t first_packet) noexcept
    : key_(key), session_(session), next_(first_packet) {}

std::array<std::uint8_t, 24> nonceOf(const wire::Header& h) noexcept {
  std::array<std::uint8_t, 24> n{};
  for (std::size_t i = 0; i < wire::kSessionSize; ++i) n[i] = h.session[i];
  for (std::size_t i = 0; i < 8; ++i) {
    n[wire::kSessionSize + i] = static_cast<std::uint8_t>(h.packet >> (8 * i));
  }
  return n;
}

std::size_t Sealer::seal(wire::Header& h, std::span<const std::uint8_t> payload,
                         std::span<std::uint8_t> out) noexcept {
  const std::size_t size = wire::kHeaderSize + payload.size() + wire::kTagSize;
  if (payload.size() > wire::kMaxPayloadSize || out.size() < size || !cryptoReady()) return 0;
  h.session = session_;
  h.packet = next_++;
  wire::encodeHeader(h, out.first<wire::kHeaderSize>());
  const std::array<std::uint8_t, 24> nonce = nonceOf(h);
  unsigned long long written = 0;  // NOLINT(google-runtime-int): libsodium's type
  crypto_aead_xchacha20poly1305_ietf_encrypt(
      out.data() + wire::kHeaderSize, &written, payload.data(), payload.size(), out.data(),
      wire::kHeaderSize, nullptr, nonce.data(), key_.bytes().data());
  return wire::kHeaderSize + static_cast<std::size_t>(written);
}

std::ptrdiff_t open(const Key& key, const wire::Header& h, std::span<const std::uint8_t> datagram,
                    std::span<std::uint8_t> plaintext) noexcept {
  if (datagram.size() < wire::kHeaderSize + wire::kTagSize || !cryptoReady()) return -1;
  const std::size_t cipher = datagram.size() - wire::kHeaderSize;
  if (plaintext.size() < cipher - wire::kTagSize) return -1;
  const std::array<std::uint8_t, 24> nonce = nonceOf(h);
  unsigned long long got = 0;  // NOLINT(google-runtime-int): libsodium's type
  if (crypto_aead_xchacha20poly1305_ietf_decrypt(
          plaintext.data(), &got, nullptr, datagram.data() + wire::kHeaderSize, cipher,
          datagram.data(), wire::kHeaderSize, nonce.data(), key.bytes().data()) != 0) {
    return -1;
  }
  return static_cast<std::ptrdiff_t>(got);
}

namespace {

template <typename Rx>
Refusal openAny(const Key& key, std::span<const std::uint8_t> bytes, std::size_t size,
                std::span<std::uint8_t> plaintext, wire::Header& h, Rx& m) noexcept {
  switch (wire::decodeHeader(bytes, h)) {
    case wire::HeaderError::kNone: break;
    case wire::HeaderError::kTruncated: return Refusal::kTruncated;
    case wire::HeaderError::kWrongVersion: return Refusal::kWrongVersion;
    case wire::HeaderError::kBadMagic:
    case wire::HeaderError::kBadField: return Refusal::kMalformed;
  }
  if (h.type != wire::kTypeOf<Rx>) return Refusal::kMalformed;  // e.g. our own, reflected
  constexpr std::size_t kSize = wire::kDatagramSizeOf<Rx>;
  if (size < kSize) return Refusal::kTruncated;
  if (size > kSize || bytes.size() != kSize) return Refusal::kOversized;
  constexpr std::size_t kPayload = wire::kPayloadSizeOf<Rx>;
  if (plaintext.size() < kPayload ||
      open(key, h, bytes, plaintext) != static_cast<std::ptrdiff_t>(kPayload)) {
    return Refusal::kBadTag;
  }
  if (!wire::decodePayload(plaintext.first(kPayload), m)) return Refusal::kMalformed;
  return Refusal::kNone;
}

}  // namespace

Refusal openDatagram(const Key& key, std::span<const std::uint8_t> bytes, std::size_t size,
                     std::span<std::uint8_t> plaintext, wire::Header& h, UpMessage& m) noexcept {
  return openAny(key, bytes, size, plaintext, h, m);
}
Refusal openDatagram(const Key& key, std::span<const std::uint8_t> bytes, std::size_t size,
                     std::span<std::uint8_t> plaintext, wire::Header& h, DownMessage& m) noexcept {
  return openAny(key, bytes, size, plaintext, h, m);
}

}  // namespace hil::link
