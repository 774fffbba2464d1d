// libFuzzer target over the UDP link's datagram decoder (hil/link/udp_crypto.hpp openDatagram,
// hil/link/udp_wire.hpp). Build and run: see tests/fuzz/README.md. Not part of CTest.
//
// Checks beyond "no crash, no out-of-bounds read, no UB" (ASan/UBSan report those):
//   - raw input, as a datagram of either type: refused with a cause, or accepted only with the
//     exact size (a random input cannot carry a valid tag: an acceptance aborts);
//   - a header that decodes re-encodes to the same 56 bytes; a payload that decodes re-encodes
//     to the same bytes (one encoding per message);
//   - a datagram sealed with the fuzz key from a message built of the input's bytes opens to
//     the same bits; the same datagram with the input's bytes XORed into it (anywhere: header,
//     ciphertext, tag) is refused unless the XOR changed nothing, and a changed header byte
//     is never accepted (the header must be authenticated).
#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <span>
#include <type_traits>

#include "hil/link/udp_crypto.hpp"
#include "hil/link/udp_wire.hpp"

namespace link = hil::link;
namespace wire = hil::link::wire;

namespace {

void check(bool ok) {
  if (!ok) std::abort();
}

const link::Key& fuzzKey() {
  static const link::Key key = [] {
    std::array<std::uint8_t, link::kKeySize> b{};
    for (std::size_t i = 0; i < b.size(); ++i) b[i] = static_cast<std::uint8_t>(i * 7 + 3);
    return link::Key(b);
  }();
  return key;
}

// The input's bytes, cycled, as the source of a message's fields.
struct Source {
  std::span<const std::uint8_t> in;
  std::size_t at{0};
  std::uint8_t byte() { return in.empty() ? 0 : in[at++ % in.size()]; }
  std::uint64_t u64() {
    std::uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(byte()) << (8 * i);
    return v;
  }
  double f64() { return std::bit_cast<double>(u64()); }
};

template <typename Message, std::size_t N>
void checkPayloadCanonical(std::span<const std::uint8_t> bytes) {
  Message m;
  if (!wire::decodePayload(bytes, m)) return;
  check(bytes.size() == N);
  std::array<std::uint8_t, N> again{};
  wire::encodePayload(m, again);
  check(std::memcmp(again.data(), bytes.data(), N) == 0);
}

template <typename Message>
void checkRaw(std::span<const std::uint8_t> bytes) {
  std::array<std::uint8_t, wire::kMaxPayloadSize> plain{};
  wire::Header h;
  Message m;
  const link::Refusal r = link::openDatagram(fuzzKey(), bytes, bytes.size(), plain, h, m);
  check(r != link::Refusal::kNone);  // no valid tag by chance
}

template <typename Message>
void checkSealed(Source& src, std::span<const std::uint8_t> mask) {
  Message m;
  m.seq = static_cast<std::uint32_t>(src.u64());
  m.sent = static_cast<std::int64_t>(src.u64());
  if constexpr (std::is_same_v<Message, hil::link::UpMessage>) {
    for (double& v : m.X_RH_d) v = src.f64();
    for (double& v : m.hand.position_d) v = src.f64();
    m.hand_valid = src.byte() & 1;
  } else {
    for (double& v : m.H_F) v = src.f64();
    m.wrench_valid = src.byte() & 1;
    for (double& v : m.q) v = src.f64();
    for (double& v : m.fingers.current) v = src.f64();
    m.avatar_mode = src.byte();
    m.arm_stopped = src.byte() & 1;
  }
  wire::Session session{};
  for (std::uint8_t& b : session) b = src.byte();
  link::Sealer sealer(fuzzKey(), session, src.u64());
  wire::Header h;
  h.type = wire::kTypeOf<Message>;
  h.side = static_cast<wire::Side>(src.byte() & 1);
  h.t_tx = static_cast<std::int64_t>(src.u64());
  h.echo_tx = static_cast<std::int64_t>(src.u64());
  h.echo_rx = static_cast<std::int64_t>(src.u64());
  constexpr std::size_t kPayload = wire::kPayloadSizeOf<Message>;
  std::array<std::uint8_t, kPayload> payload{};
  wire::encodePayload(m, payload);
  std::array<std::uint8_t, wire::kMaxDatagramSize> d{};
  const std::size_t n = sealer.seal(h, payload, d);
  check(n == wire::kDatagramSizeOf<Message>);

  std::array<std::uint8_t, wire::kMaxPayloadSize> plain{};
  wire::Header got_h;
  Message got;
  check(link::openDatagram(fuzzKey(), std::span<const std::uint8_t>(d.data(), n), n, plain, got_h,
                           got) == link::Refusal::kNone);
  std::array<std::uint8_t, kPayload> again{};
  wire::encodePayload(got, again);
  check(again == payload);
  check(got_h.packet == h.packet && got_h.session == session && got_h.t_tx == h.t_tx &&
        got_h.echo_tx == h.echo_tx && got_h.echo_rx == h.echo_rx && got_h.side == h.side);

  // XOR the mask in; refused unless nothing changed.
  bool changed = false;
  for (std::size_t i = 0; i < mask.size() && i < n; ++i) {
    d[i] ^= mask[i];
    changed = changed || mask[i] != 0;
  }
  const link::Refusal r = link::openDatagram(fuzzKey(), std::span<const std::uint8_t>(d.data(), n),
                                             n, plain, got_h, got);
  check(changed ? r != link::Refusal::kNone : r == link::Refusal::kNone);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> bytes(data, size);

  wire::Header h;
  if (wire::decodeHeader(bytes, h) == wire::HeaderError::kNone) {
    check(size >= wire::kHeaderSize);
    std::array<std::uint8_t, wire::kHeaderSize> again{};
    wire::encodeHeader(h, again);
    check(std::memcmp(again.data(), data, wire::kHeaderSize) == 0);
  }
  checkPayloadCanonical<hil::link::UpMessage, wire::kUpPayloadSize>(bytes);
  checkPayloadCanonical<hil::link::DownMessage, wire::kDownPayloadSize>(bytes);
  checkRaw<hil::link::UpMessage>(bytes);
  checkRaw<hil::link::DownMessage>(bytes);

  // First byte: which type to seal; the rest: field bytes and the XOR mask (its second half).
  if (size > 0) {
    Source src{bytes.subspan(1)};
    const std::span<const std::uint8_t> mask = bytes.subspan(1 + (size - 1) / 2);
    if (data[0] & 1) {
      checkSealed<hil::link::UpMessage>(src, mask);
    } else {
      checkSealed<hil::link::DownMessage>(src, mask);
    }
  }
  return 0;
}
