// The link's datagram layout (hil/link/udp_wire.hpp) against bytes written out by hand from the
// layout table, and the sealed datagram opened by libsodium directly with a nonce and
// additional data assembled by hand: the header, the nonce construction and the payload order
// are checked independently of the code that writes them.
#include <gtest/gtest.h>
#include <sodium.h>

#include <array>
#include <bit>
#include <cstdint>
#include <limits>
#include <vector>

#include "hil/link/udp_crypto.hpp"
#include "hil/link/udp_wire.hpp"

namespace hil::link {
namespace {

using Bytes = std::vector<std::uint8_t>;

// A double's bytes as written by hand from its IEEE-754 binary64 pattern, least significant
// byte first.
Bytes le64(std::uint64_t v) {
  Bytes b;
  for (int i = 0; i < 8; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  return b;
}
void append(Bytes& to, const Bytes& b) { to.insert(to.end(), b.begin(), b.end()); }

DownMessage handDown() {
  DownMessage m;
  m.seq = 0x01020304;
  m.sent = 0x1122334455667788;
  m.H_F = {1.0, -2.0, 0.5, 0.0, -0.0, std::numeric_limits<double>::infinity()};
  m.wrench_valid = true;
  m.q = {std::numeric_limits<double>::quiet_NaN(),
         -std::numeric_limits<double>::infinity(),
         2.0,
         0.25,
         1.5,
         -1.0,
         std::numeric_limits<double>::max()};
  m.fingers.current = {0.125, 4.0, 3.0, std::numeric_limits<double>::denorm_min(), 0.0};
  m.avatar_mode = 3;
  m.arm_stopped = true;
  return m;
}

// The payload of handDown(), byte by byte from the table in udp_wire.hpp.
Bytes handDownPayload() {
  Bytes b = {0x04, 0x03, 0x02, 0x01,                            // seq
             0x88, 0x77, 0x66, 0x55, 0x44, 0x33, 0x22, 0x11};   // sent
  append(b, {0, 0, 0, 0, 0, 0, 0xF0, 0x3F});                    // H_F: 1.0
  append(b, {0, 0, 0, 0, 0, 0, 0x00, 0xC0});                    // -2.0
  append(b, {0, 0, 0, 0, 0, 0, 0xE0, 0x3F});                    // 0.5
  append(b, {0, 0, 0, 0, 0, 0, 0x00, 0x00});                    // 0.0
  append(b, {0, 0, 0, 0, 0, 0, 0x00, 0x80});                    // -0.0
  append(b, {0, 0, 0, 0, 0, 0, 0xF0, 0x7F});                    // +inf
  b.push_back(0x01);                                            // wrench_valid
  append(b, {0, 0, 0, 0, 0, 0, 0xF8, 0x7F});                    // q: quiet NaN
  append(b, {0, 0, 0, 0, 0, 0, 0xF0, 0xFF});                    // -inf
  append(b, {0, 0, 0, 0, 0, 0, 0x00, 0x40});                    // 2.0
  append(b, {0, 0, 0, 0, 0, 0, 0xD0, 0x3F});                    // 0.25
  append(b, {0, 0, 0, 0, 0, 0, 0xF8, 0x3F});                    // 1.5
  append(b, {0, 0, 0, 0, 0, 0, 0xF0, 0xBF});                    // -1.0
  append(b, {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xEF, 0x7F});  // DBL_MAX
  append(b, {0, 0, 0, 0, 0, 0, 0xC0, 0x3F});                    // fingers: 0.125
  append(b, {0, 0, 0, 0, 0, 0, 0x10, 0x40});                    // 4.0
  append(b, {0, 0, 0, 0, 0, 0, 0x08, 0x40});                    // 3.0
  append(b, {0x01, 0, 0, 0, 0, 0, 0x00, 0x00});                 // smallest subnormal
  append(b, {0, 0, 0, 0, 0, 0, 0x00, 0x00});                    // 0.0
  b.push_back(0x03);                                            // avatar_mode
  b.push_back(0x01);                                            // arm_stopped
  return b;
}

wire::Header handHeader() {
  wire::Header h;
  h.type = wire::MessageType::kDown;
  h.side = wire::Side::kRight;
  for (std::uint8_t i = 0; i < 16; ++i) h.session[i] = i;
  h.packet = 0x0102030405060708;
  h.t_tx = -1;
  h.echo_tx = wire::kNoEcho;
  h.echo_rx = 1000;
  return h;
}

Bytes handHeaderBytes() {
  Bytes b = {0x48, 0x4C, 0x4E, 0x4B,                            // "HLNK"
             0x01, 0x02, 0x01, 0x00};                           // version 1, down, right, reserved
  for (std::uint8_t i = 0; i < 16; ++i) b.push_back(i);         // session
  append(b, {0x08, 0x07, 0x06, 0x05, 0x04, 0x03, 0x02, 0x01});  // packet
  append(b, {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF});  // t_tx = -1
  append(b, {0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x80});  // echo_tx = INT64_MIN
  append(b, {0xE8, 0x03, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00});  // echo_rx = 1000
  return b;
}

TEST(LinkWire, SizesFollowTheTable) {
  EXPECT_EQ(handHeaderBytes().size(), 56U);
  EXPECT_EQ(handDownPayload().size(), 159U);
  EXPECT_EQ(wire::kUpDatagramSize, 285U);
  EXPECT_EQ(wire::kDownDatagramSize, 231U);
}

TEST(LinkWire, HeaderBytesAreTheHandWrittenOnes) {
  std::array<std::uint8_t, wire::kHeaderSize> out{};
  wire::encodeHeader(handHeader(), out);
  EXPECT_EQ(Bytes(out.begin(), out.end()), handHeaderBytes());

  const Bytes hand = handHeaderBytes();
  wire::Header h;
  ASSERT_EQ(wire::decodeHeader(hand, h), wire::HeaderError::kNone);
  EXPECT_EQ(h.type, wire::MessageType::kDown);
  EXPECT_EQ(h.side, wire::Side::kRight);
  EXPECT_EQ(h.session, handHeader().session);
  EXPECT_EQ(h.packet, 0x0102030405060708U);
  EXPECT_EQ(h.t_tx, -1);
  EXPECT_EQ(h.echo_tx, std::numeric_limits<std::int64_t>::min());
  EXPECT_EQ(h.echo_rx, 1000);
}

TEST(LinkWire, DownPayloadBytesAreTheHandWrittenOnes) {
  std::array<std::uint8_t, wire::kDownPayloadSize> out{};
  wire::encodePayload(handDown(), out);
  EXPECT_EQ(Bytes(out.begin(), out.end()), handDownPayload());
}

TEST(LinkWire, UpPayloadFieldOffsets) {
  // Three fields placed where the table says: seq at 0, X_RH_d[15] at 12 + 15 * 8 = 132,
  // hand.position_d[8] at 140 + 8 * 8 = 204, hand_valid at 212.
  UpMessage m;
  m.seq = 0xA1B2C3D4;
  m.X_RH_d[15] = -2.0;
  m.hand.position_d[8] = 0.5;
  m.hand_valid = true;
  std::array<std::uint8_t, wire::kUpPayloadSize> out{};
  wire::encodePayload(m, out);
  EXPECT_EQ(Bytes(out.begin(), out.begin() + 4), (Bytes{0xD4, 0xC3, 0xB2, 0xA1}));
  EXPECT_EQ(Bytes(out.begin() + 132, out.begin() + 140), le64(0xC000000000000000));
  EXPECT_EQ(Bytes(out.begin() + 204, out.begin() + 212), le64(0x3FE0000000000000));
  EXPECT_EQ(out[212], 1);
  // Column-major identity: X_RH_d[0], [5], [10] are 1.0 (bytes at 12, 52, 92), [1] is 0.
  EXPECT_EQ(Bytes(out.begin() + 12, out.begin() + 20), le64(0x3FF0000000000000));
  EXPECT_EQ(Bytes(out.begin() + 52, out.begin() + 60), le64(0x3FF0000000000000));
  EXPECT_EQ(Bytes(out.begin() + 92, out.begin() + 100), le64(0x3FF0000000000000));
  EXPECT_EQ(Bytes(out.begin() + 20, out.begin() + 28), le64(0));
}

TEST(LinkWire, SealedDatagramOpensWithAHandAssembledNonceAndHeader) {
  ASSERT_TRUE(cryptoReady());
  std::array<std::uint8_t, kKeySize> key_bytes{};
  for (std::size_t i = 0; i < key_bytes.size(); ++i)
    key_bytes[i] = static_cast<std::uint8_t>(0xA0 + i);
  const Key key(key_bytes);
  const wire::Header given = handHeader();
  Sealer sealer(key, given.session, given.packet);
  wire::Header h = given;
  std::array<std::uint8_t, wire::kDownPayloadSize> payload{};
  wire::encodePayload(handDown(), payload);
  std::array<std::uint8_t, wire::kMaxDatagramSize> out{};
  const std::size_t n = sealer.seal(h, payload, out);
  ASSERT_EQ(n, 231U);
  const Bytes header = handHeaderBytes();
  EXPECT_EQ(Bytes(out.begin(), out.begin() + 56), header);
  EXPECT_EQ(sealer.nextPacket(), given.packet + 1);

  // The nonce by hand: header bytes 8..31 (session, then packet little-endian).
  const Bytes nonce(header.begin() + 8, header.begin() + 32);
  ASSERT_EQ(nonce.size(), 24U);
  Bytes plain(159);
  unsigned long long got = 0;  // NOLINT(google-runtime-int): libsodium's type
  ASSERT_EQ(crypto_aead_xchacha20poly1305_ietf_decrypt(plain.data(), &got, nullptr, out.data() + 56,
                                                       n - 56, header.data(), header.size(),
                                                       nonce.data(), key_bytes.data()),
            0);
  EXPECT_EQ(got, 159U);
  EXPECT_EQ(plain, handDownPayload());

  // The header is the additional data: one changed bit of it (t_tx) fails the tag.
  Bytes altered = header;
  altered[32] ^= 0x01;
  EXPECT_NE(crypto_aead_xchacha20poly1305_ietf_decrypt(plain.data(), &got, nullptr, out.data() + 56,
                                                       n - 56, altered.data(), altered.size(),
                                                       nonce.data(), key_bytes.data()),
            0);
}

std::uint64_t bits(double v) { return std::bit_cast<std::uint64_t>(v); }

TEST(LinkWire, EveryDownFieldRoundTripsBitForBit) {
  const DownMessage m = handDown();
  std::array<std::uint8_t, wire::kDownPayloadSize> out{};
  wire::encodePayload(m, out);
  DownMessage back;
  ASSERT_TRUE(wire::decodePayload(out, back));
  EXPECT_EQ(back.seq, m.seq);
  EXPECT_EQ(back.sent, m.sent);
  for (std::size_t i = 0; i < 6; ++i) EXPECT_EQ(bits(back.H_F[i]), bits(m.H_F[i])) << i;
  for (std::size_t i = 0; i < 7; ++i) EXPECT_EQ(bits(back.q[i]), bits(m.q[i])) << i;
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(bits(back.fingers.current[i]), bits(m.fingers.current[i])) << i;
  }
  EXPECT_TRUE(back.wrench_valid);
  EXPECT_EQ(back.avatar_mode, 3);
  EXPECT_TRUE(back.arm_stopped);
}

TEST(LinkWire, DecodeRefusesWrongSizesAndNonBooleanBytes) {
  std::array<std::uint8_t, wire::kDownPayloadSize> out{};
  wire::encodePayload(handDown(), out);
  DownMessage back;
  EXPECT_FALSE(wire::decodePayload(std::span<const std::uint8_t>(out.data(), 158), back));
  out[60] = 2;  // wrench_valid
  EXPECT_FALSE(wire::decodePayload(out, back));
  std::array<std::uint8_t, wire::kUpPayloadSize> up{};
  up[212] = 0xFF;  // hand_valid
  UpMessage u;
  EXPECT_FALSE(wire::decodePayload(up, u));
  up[212] = 0;
  EXPECT_TRUE(wire::decodePayload(up, u));
}

TEST(LinkWire, HeaderErrorsInOrder) {
  Bytes b = handHeaderBytes();
  wire::Header h;
  EXPECT_EQ(wire::decodeHeader(Bytes(b.begin(), b.begin() + 4), h), wire::HeaderError::kTruncated);
  EXPECT_EQ(wire::decodeHeader(Bytes(b.begin(), b.begin() + 55), h), wire::HeaderError::kTruncated);
  Bytes v2 = b;
  v2[4] = 2;
  EXPECT_EQ(wire::decodeHeader(v2, h), wire::HeaderError::kWrongVersion);
  // A version-2 datagram is "wrong version" even when it is shorter than our header.
  EXPECT_EQ(wire::decodeHeader(Bytes(v2.begin(), v2.begin() + 5), h),
            wire::HeaderError::kWrongVersion);
  Bytes magic = b;
  magic[0] = 'X';
  EXPECT_EQ(wire::decodeHeader(magic, h), wire::HeaderError::kBadMagic);
  for (const auto& [at, value] : {std::pair{5, 3}, {5, 0}, {6, 2}, {7, 1}}) {
    Bytes bad = b;
    bad[static_cast<std::size_t>(at)] = static_cast<std::uint8_t>(value);
    EXPECT_EQ(wire::decodeHeader(bad, h), wire::HeaderError::kBadField) << at << " " << value;
  }
}

}  // namespace
}  // namespace hil::link
