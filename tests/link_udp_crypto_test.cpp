// Sealing and opening (hil/link/udp_crypto.hpp), nonce uniqueness within and across sessions,
// and the replay window (hil/link/udp_replay.hpp) on sequences worked through by hand.
#include <gtest/gtest.h>

#include <time.h>

#include <array>
#include <cstdint>
#include <set>
#include <vector>

#include "hil/link/udp_crypto.hpp"
#include "hil/link/udp_replay.hpp"
#include "hil/link/udp_wire.hpp"

namespace hil::link {
namespace {

std::array<std::uint8_t, wire::kUpPayloadSize> somePayload() {
  UpMessage m;
  m.seq = 7;
  m.X_RH_d[12] = 0.3;
  std::array<std::uint8_t, wire::kUpPayloadSize> p{};
  wire::encodePayload(m, p);
  return p;
}

TEST(LinkCrypto, OpensWithTheKeyAndOnlyWithIt) {
  const Key key = Key::random();
  const Key other = Key::random();
  ASSERT_NE(key.bytes(), other.bytes());
  Sealer sealer(key);
  const auto payload = somePayload();
  wire::Header h;
  std::array<std::uint8_t, wire::kMaxDatagramSize> d{};
  const std::size_t n = sealer.seal(h, payload, d);
  ASSERT_EQ(n, wire::kUpDatagramSize);
  wire::Header parsed;
  ASSERT_EQ(wire::decodeHeader(std::span<const std::uint8_t>(d.data(), n), parsed),
            wire::HeaderError::kNone);
  std::array<std::uint8_t, wire::kMaxPayloadSize> plain{};
  EXPECT_EQ(open(key, parsed, std::span<const std::uint8_t>(d.data(), n), plain),
            static_cast<std::ptrdiff_t>(payload.size()));
  EXPECT_EQ(std::vector<std::uint8_t>(plain.begin(), plain.begin() + payload.size()),
            std::vector<std::uint8_t>(payload.begin(), payload.end()));
  EXPECT_EQ(open(other, parsed, std::span<const std::uint8_t>(d.data(), n), plain), -1);
  // One flipped bit anywhere after the header: the ciphertext or the tag.
  for (const std::size_t at : {wire::kHeaderSize, n / 2, n - 1}) {
    auto bad = d;
    bad[at] ^= 0x80;
    EXPECT_EQ(open(key, parsed, std::span<const std::uint8_t>(bad.data(), n), plain), -1) << at;
  }
}

TEST(LinkCrypto, NoncesNeverRepeatWithinOrAcrossSessions) {
  // 1000 sessions of one datagram each plus one session of 1000 datagrams, all with one key:
  // 2000 different nonces (header bytes 8..31), and 1001 different session prefixes.
  const Key key = Key::random();
  const auto payload = somePayload();
  std::set<std::vector<std::uint8_t>> nonces;
  std::set<wire::Session> sessions;
  std::array<std::uint8_t, wire::kMaxDatagramSize> d{};
  for (int s = 0; s < 1000; ++s) {
    Sealer sealer(key);
    wire::Header h;
    ASSERT_EQ(sealer.seal(h, payload, d), wire::kUpDatagramSize);
    nonces.emplace(d.begin() + 8, d.begin() + 32);
    sessions.insert(sealer.session());
  }
  Sealer one(key);
  sessions.insert(one.session());
  std::uint64_t previous = 0;
  for (int i = 0; i < 1000; ++i) {
    wire::Header h;
    ASSERT_EQ(one.seal(h, payload, d), wire::kUpDatagramSize);
    nonces.emplace(d.begin() + 8, d.begin() + 32);
    if (i > 0) {
      EXPECT_EQ(h.packet, previous + 1);
    }
    previous = h.packet;
  }
  EXPECT_EQ(nonces.size(), 2000U);
  EXPECT_EQ(sessions.size(), 1001U);
}

TEST(LinkCrypto, ARestartedSenderStartsAboveItsOldPacketNumbers) {
  // The counter starts at CLOCK_REALTIME [ns]: a session started later begins above every
  // number an earlier one used (here 1000 datagrams), so the receiver's window takes it.
  timespec before{};
  clock_gettime(CLOCK_REALTIME, &before);
  const Key key = Key::random();
  Sealer first(key);
  const std::uint64_t t0 = static_cast<std::uint64_t>(before.tv_sec) * 1'000'000'000ULL +
                           static_cast<std::uint64_t>(before.tv_nsec);
  EXPECT_GE(first.nextPacket(), t0);
  EXPECT_LT(first.nextPacket(), t0 + 10'000'000'000ULL);  // within 10 s of "now"
  const auto payload = somePayload();
  std::array<std::uint8_t, wire::kMaxDatagramSize> d{};
  for (int i = 0; i < 1000; ++i) {
    wire::Header h;
    ASSERT_GT(first.seal(h, payload, d), 0U);
  }
  timespec pause{0, 2'000'000};  // 2 ms: more nanoseconds than datagrams sent
  nanosleep(&pause, nullptr);
  Sealer second(key);
  EXPECT_GT(second.nextPacket(), first.nextPacket());
}

TEST(LinkCrypto, SealRefusesAnOutputBufferTooSmall) {
  Sealer sealer(Key::random());
  const auto payload = somePayload();
  std::array<std::uint8_t, wire::kUpDatagramSize - 1> small{};
  wire::Header h;
  EXPECT_EQ(sealer.seal(h, payload, small), 0U);
}

using V = ReplayWindow::Verdict;

TEST(LinkReplayWindow, NewestLateAndReplayByHand) {
  ReplayWindow w;
  EXPECT_EQ(w.accept(100), V::kNewest);
  EXPECT_EQ(w.accept(100), V::kReplay);  // the same again
  EXPECT_EQ(w.accept(103), V::kNewest);  // 101, 102 skipped
  EXPECT_EQ(w.accept(101), V::kLate);    // overtaken, first time
  EXPECT_EQ(w.accept(101), V::kReplay);  // second time
  EXPECT_EQ(w.accept(102), V::kLate);
  EXPECT_EQ(w.accept(99), V::kLate);  // below the first, still inside the window
  EXPECT_EQ(w.accept(104), V::kNewest);
  EXPECT_EQ(w.newest(), 104U);
}

TEST(LinkReplayWindow, TheWindowIs1024Numbers) {
  ReplayWindow w;
  ASSERT_EQ(w.accept(5000), V::kNewest);
  // Inside: 5000 - 1023 = 3977 is the oldest the window still knows; 3976 is beyond it.
  EXPECT_EQ(w.accept(3977), V::kLate);
  EXPECT_EQ(w.accept(3976), V::kReplay);
  // Sliding by 1000 keeps the bits of 5000 and 3977 (both still within 1024 of 6000? 3977 is
  // not: 6000 - 1023 = 4977), so 5000 is a replay and 4977 is late, 4976 too old.
  ASSERT_EQ(w.accept(6000), V::kNewest);
  EXPECT_EQ(w.accept(5000), V::kReplay);
  EXPECT_EQ(w.accept(4977), V::kLate);
  EXPECT_EQ(w.accept(4976), V::kReplay);
  // A slide by exactly 1024 clears everything: 6000 is then just beyond the window.
  ASSERT_EQ(w.accept(7024), V::kNewest);
  EXPECT_EQ(w.accept(6000), V::kReplay);
  EXPECT_EQ(w.accept(6001), V::kLate);
  // A ring slot reused after the slide is not mistaken for a seen number: 6001 + 1024 = 7025.
  EXPECT_EQ(w.accept(7025), V::kNewest);
  EXPECT_EQ(w.accept(7023), V::kLate);
}

TEST(LinkReplayWindow, ALargeJumpForgetsEverything) {
  ReplayWindow w;
  for (std::uint64_t n = 10; n < 20; ++n) ASSERT_EQ(w.accept(n), V::kNewest);
  ASSERT_EQ(w.accept(1'000'000), V::kNewest);
  EXPECT_EQ(w.accept(19), V::kReplay);            // far below
  EXPECT_EQ(w.accept(1'000'000 - 64), V::kLate);  // never seen: late, not a replay
  EXPECT_EQ(w.accept(1'000'000 - 1023), V::kLate);
}

}  // namespace
}  // namespace hil::link
