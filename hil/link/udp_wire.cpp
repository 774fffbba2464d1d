#include "hil/link/udp_wire.hpp"

#include <bit>
#include <cstring>

namespace hil::link::wire {
namespace {

// The layout is fixed: a change of a message's arrays must be a new version, not a silent shift.
static_assert(std::tuple_size_v<decltype(UpMessage::X_RH_d)> == 16);
static_assert(std::tuple_size_v<decltype(controllers::HandCommand::position_d)> == 9);
static_assert(kUpPayloadSize == 4 + 8 + 16 * 8 + 9 * 8 + 1);
static_assert(std::tuple_size_v<decltype(DownMessage::H_F)> == 6);
static_assert(std::tuple_size_v<decltype(DownMessage::q)> == 7);
static_assert(std::tuple_size_v<decltype(controllers::FingerFeedback::current)> == 5);
static_assert(kDownPayloadSize == 4 + 8 + 6 * 8 + 1 + 7 * 8 + 5 * 8 + 1 + 1);

// Writers and readers over a cursor; the callers size their spans exactly, so no bounds checks
// inside (decode checks the length once up front).
struct Writer {
  std::uint8_t* p;
  void u8(std::uint8_t v) noexcept { *p++ = v; }
  void u32(std::uint32_t v) noexcept {
    for (int i = 0; i < 4; ++i) *p++ = static_cast<std::uint8_t>(v >> (8 * i));
  }
  void u64(std::uint64_t v) noexcept {
    for (int i = 0; i < 8; ++i) *p++ = static_cast<std::uint8_t>(v >> (8 * i));
  }
  void i64(std::int64_t v) noexcept { u64(static_cast<std::uint64_t>(v)); }
  void f64(double v) noexcept { u64(std::bit_cast<std::uint64_t>(v)); }
  void boolean(bool v) noexcept { u8(v ? 1 : 0); }
  template <std::size_t N>
  void f64s(const std::array<double, N>& a) noexcept {
    for (double v : a) f64(v);
  }
};

struct Reader {
  const std::uint8_t* p;
  bool ok{true};
  std::uint8_t u8() noexcept { return *p++; }
  std::uint32_t u32() noexcept {
    std::uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(*p++) << (8 * i);
    return v;
  }
  std::uint64_t u64() noexcept {
    std::uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(*p++) << (8 * i);
    return v;
  }
  std::int64_t i64() noexcept { return static_cast<std::int64_t>(u64()); }
  double f64() noexcept { return std::bit_cast<double>(u64()); }
  bool boolean() noexcept {
    const std::uint8_t b = u8();
    if (b > 1) ok = false;  // one encoding per value: a 2 is a broken sender, not "true"
    return b == 1;
  }
  template <std::size_t N>
  void f64s(std::array<double, N>& a) noexcept {
    for (double& v : a) v = f64();
  }
};

}  // namespace

std::size_t datagramSize(MessageType type) noexcept {
  switch (type) {
    case MessageType::kUp: return kUpDatagramSize;
    case MessageType::kDown: return kDownDatagramSize;
  }
  return 0;
}

void encodeHeader(const Header& h, std::span<std::uint8_t, kHeaderSize> out) noexcept {
  Writer w{out.data()};
  for (std::uint8_t b : kMagic) w.u8(b);
  w.u8(h.version);
  w.u8(static_cast<std::uint8_t>(h.type));
  w.u8(static_cast<std::uint8_t>(h.side));
  w.u8(0);
  for (std::uint8_t b : h.session) w.u8(b);
  w.u64(h.packet);
  w.i64(h.t_tx);
  w.i64(h.echo_tx);
  w.i64(h.echo_rx);
}

HeaderError decodeHeader(std::span<const std::uint8_t> datagram, Header& h) noexcept {
  // Magic and version first: a later version may have another header size, and should be
  // counted as "wrong version", not as truncated.
  if (datagram.size() < kMagic.size() + 1) return HeaderError::kTruncated;
  if (std::memcmp(datagram.data(), kMagic.data(), kMagic.size()) != 0) {
    return HeaderError::kBadMagic;
  }
  if (datagram[4] != kWireVersion) return HeaderError::kWrongVersion;
  if (datagram.size() < kHeaderSize) return HeaderError::kTruncated;
  Reader r{datagram.data() + 4};
  h.version = r.u8();
  const std::uint8_t type = r.u8();
  const std::uint8_t side = r.u8();
  const std::uint8_t reserved = r.u8();
  if ((type != 1 && type != 2) || side > 1 || reserved != 0) return HeaderError::kBadField;
  h.type = static_cast<MessageType>(type);
  h.side = static_cast<Side>(side);
  for (std::uint8_t& b : h.session) b = r.u8();
  h.packet = r.u64();
  h.t_tx = r.i64();
  h.echo_tx = r.i64();
  h.echo_rx = r.i64();
  return HeaderError::kNone;
}

void encodePayload(const UpMessage& m, std::span<std::uint8_t, kUpPayloadSize> out) noexcept {
  Writer w{out.data()};
  w.u32(m.seq);
  w.i64(m.sent);
  w.f64s(m.X_RH_d);
  w.f64s(m.hand.position_d);
  w.boolean(m.hand_valid);
}

void encodePayload(const DownMessage& m, std::span<std::uint8_t, kDownPayloadSize> out) noexcept {
  Writer w{out.data()};
  w.u32(m.seq);
  w.i64(m.sent);
  w.f64s(m.H_F);
  w.boolean(m.wrench_valid);
  w.f64s(m.q);
  w.f64s(m.fingers.current);
  w.u8(m.avatar_mode);
  w.boolean(m.arm_stopped);
}

bool decodePayload(std::span<const std::uint8_t> in, UpMessage& m) noexcept {
  if (in.size() != kUpPayloadSize) return false;
  Reader r{in.data()};
  m.seq = r.u32();
  m.sent = r.i64();
  r.f64s(m.X_RH_d);
  r.f64s(m.hand.position_d);
  m.hand_valid = r.boolean();
  return r.ok;
}

bool decodePayload(std::span<const std::uint8_t> in, DownMessage& m) noexcept {
  if (in.size() != kDownPayloadSize) return false;
  Reader r{in.data()};
  m.seq = r.u32();
  m.sent = r.i64();
  r.f64s(m.H_F);
  m.wrench_valid = r.boolean();
  r.f64s(m.q);
  r.f64s(m.fingers.current);
  m.avatar_mode = r.u8();
  m.arm_stopped = r.boolean();
  return r.ok;
}

}  // namespace hil::link::wire
