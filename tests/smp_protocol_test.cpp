// SMP over CAN: frames worked out by hand from the layout in devices.md (identifier bases,
// D-Len byte, fragments [remaining][0x84/0x85/0x86][<= 6 bytes], little-endian IEEE floats),
// the reassembling parser's rejections, and the hand URI.
//
// Float bit patterns used (IEEE-754 binary32): 45.0 = 0x42340000, 0.01 = 0x3C23D70A,
// 90.0 = 0x42B40000, 0.25 = 0x3E800000, 1.0 = 0x3F800000, -2.0 = 0xC0000000, 0.5 = 0x3F000000.
#include <gtest/gtest.h>

#include <array>
#include <cstring>
#include <initializer_list>
#include <vector>

#include "drivers/smp/smp_protocol.hpp"

namespace hil::drivers::smp {
namespace {

can_frame frame(canid_t id, std::initializer_list<std::uint8_t> data) {
  can_frame f{};
  f.can_id = id;
  f.len = static_cast<std::uint8_t>(data.size());
  std::size_t k = 0;
  for (const std::uint8_t b : data) f.data[k++] = b;
  return f;
}

void expectFrame(const can_frame& f, canid_t id, std::initializer_list<std::uint8_t> data) {
  EXPECT_EQ(f.can_id, id);
  ASSERT_EQ(f.len, data.size());
  std::size_t k = 0;
  for (const std::uint8_t b : data) {
    EXPECT_EQ(f.data[k], b) << "byte " << k;
    ++k;
  }
  for (; k < 8; ++k) EXPECT_EQ(f.data[k], 0) << "padding byte " << k;
}

TEST(SmpProtocol, IdentifiersFollowTheBitLayout) {
  // bit 8 module id, bit 9 from module, bit 10 normal: 0x500 / 0x700 / 0x300 + id.
  EXPECT_EQ(canIdOf(Origin::kHost, 12), 0x50Cu);
  EXPECT_EQ(canIdOf(Origin::kModule, 12), 0x70Cu);
  EXPECT_EQ(canIdOf(Origin::kDiagnosis, 12), 0x30Cu);
  EXPECT_EQ(canIdOf(Origin::kModule, 0xFF), 0x7FFu);
}

TEST(SmpProtocol, MovePosIsOneFrame) {
  std::array<can_frame, kMaxFrames> out{};
  ASSERT_EQ(encodeMessage(makeMovePos(12, 45.0F), out), 1u);
  expectFrame(out[0], 0x50C, {0x05, 0xB0, 0x00, 0x00, 0x34, 0x42});
}

TEST(SmpProtocol, GetStateRequestIsOneFrame) {
  std::array<can_frame, kMaxFrames> out{};
  ASSERT_EQ(encodeMessage(makeGetState(12, 0.01F, kStatePosition | kStateCurrent), out), 1u);
  expectFrame(out[0], 0x50C, {0x06, 0x95, 0x0A, 0xD7, 0x23, 0x3C, 0x05});
}

TEST(SmpProtocol, BareCommandsAndReplies) {
  std::array<can_frame, kMaxFrames> out{};
  ASSERT_EQ(encodeMessage(makeCommand(12, Command::kAck), out), 1u);
  expectFrame(out[0], 0x50C, {0x01, 0x8B});
  ASSERT_EQ(encodeMessage(makeCommand(14, Command::kFastStop), out), 1u);
  expectFrame(out[0], 0x50E, {0x01, 0x90});
  ASSERT_EQ(encodeMessage(makeOk(12, Command::kReference), out), 1u);
  expectFrame(out[0], 0x70C, {0x03, 0x92, 0x4F, 0x4B});
  ASSERT_EQ(encodeMessage(makeFailure(12, 0xB0, ErrorCode::kNotReferenced), out), 1u);
  expectFrame(out[0], 0x70C, {0x02, 0xB0, 0x06});
  ASSERT_EQ(encodeMessage(makeErrorImpulse(12, ErrorCode::kFastStop), out), 1u);
  expectFrame(out[0], 0x30C, {0x02, 0x88, 0xD9});
}

TEST(SmpProtocol, StateOfPositionAndCurrentIsTwoFragments) {
  // D-Len 1 + 4 + 4 + 2 = 11 > 7: START with 6 bytes (remaining 11), END with 5 (remaining 5).
  ModuleState s;
  s.position_deg = 90.0F;
  s.current_A = 0.25F;
  s.flags = kFlagReferenced | kFlagPosReached;
  std::array<can_frame, kMaxFrames> out{};
  ASSERT_EQ(encodeMessage(makeState(13, kStatePosition | kStateCurrent, s), out), 2u);
  expectFrame(out[0], 0x70D, {0x0B, 0x84, 0x95, 0x00, 0x00, 0xB4, 0x42, 0x00});
  expectFrame(out[1], 0x70D, {0x05, 0x86, 0x00, 0x80, 0x3E, 0x81, 0x00});
}

TEST(SmpProtocol, FullStateIsStartMiddleEnd) {
  // D-Len 15: START 6 bytes (remaining 15), MIDDLE 6 (remaining 9), END 3 (remaining 3).
  ModuleState s;
  s.position_deg = 1.0F;
  s.velocity_deg_s = -2.0F;
  s.current_A = 0.5F;
  s.flags = kFlagReferenced | kFlagMoving;
  std::array<can_frame, kMaxFrames> out{};
  ASSERT_EQ(encodeMessage(makeState(12, 0x07, s), out), 3u);
  expectFrame(out[0], 0x70C, {0x0F, 0x84, 0x95, 0x00, 0x00, 0x80, 0x3F, 0x00});
  expectFrame(out[1], 0x70C, {0x09, 0x85, 0x00, 0x00, 0xC0, 0x00, 0x00, 0x00});
  expectFrame(out[2], 0x70C, {0x03, 0x86, 0x3F, 0x03, 0x00});
}

TEST(SmpProtocol, ParserReassemblesHandWrittenFragments) {
  FrameParser parser(Origin::kModule, 12, 5);
  Message m;
  EXPECT_EQ(parser.feed(frame(0x70C, {0x0F, 0x84, 0x95, 0x00, 0x00, 0x80, 0x3F, 0x00}), m),
            FeedResult::kFragment);
  EXPECT_EQ(parser.feed(frame(0x70C, {0x09, 0x85, 0x00, 0x00, 0xC0, 0x00, 0x00, 0x00}), m),
            FeedResult::kFragment);
  ASSERT_EQ(parser.feed(frame(0x70C, {0x03, 0x86, 0x3F, 0x03, 0x00}), m), FeedResult::kMessage);
  EXPECT_EQ(m.module, 12);
  EXPECT_EQ(m.origin, Origin::kModule);
  EXPECT_EQ(m.d_len, 15);
  ModuleState s;
  ASSERT_TRUE(decodeState(m, 0x07, s));
  EXPECT_EQ(s.position_deg, 1.0F);
  EXPECT_EQ(s.velocity_deg_s, -2.0F);
  EXPECT_EQ(s.current_A, 0.5F);
  EXPECT_EQ(s.flags, kFlagReferenced | kFlagMoving);
  EXPECT_EQ(s.error, 0);
  // The same bytes do not decode as another mode's reply.
  EXPECT_FALSE(decodeState(m, kStatePosition | kStateCurrent, s));
  EXPECT_EQ(parser.counters().frames, 3u);
  EXPECT_EQ(parser.counters().fragments, 3u);
  EXPECT_EQ(parser.counters().messages, 1u);
}

TEST(SmpProtocol, FragmentsOfTwoModulesInterleave) {
  FrameParser parser(Origin::kModule, 12, 5);
  Message m;
  EXPECT_EQ(parser.feed(frame(0x70C, {0x0B, 0x84, 0x95, 0x00, 0x00, 0xB4, 0x42, 0x00}), m),
            FeedResult::kFragment);
  EXPECT_EQ(parser.feed(frame(0x70D, {0x0B, 0x84, 0x95, 0x00, 0x00, 0x80, 0x3F, 0x00}), m),
            FeedResult::kFragment);
  ASSERT_EQ(parser.feed(frame(0x70D, {0x05, 0x86, 0x00, 0x00, 0x3F, 0x01, 0x00}), m),
            FeedResult::kMessage);
  ModuleState s;
  ASSERT_TRUE(decodeState(m, kStatePosition | kStateCurrent, s));
  EXPECT_EQ(m.module, 13);
  EXPECT_EQ(s.position_deg, 1.0F);
  EXPECT_EQ(s.current_A, 0.5F);
  ASSERT_EQ(parser.feed(frame(0x70C, {0x05, 0x86, 0x00, 0x80, 0x3E, 0x81, 0x00}), m),
            FeedResult::kMessage);
  ASSERT_TRUE(decodeState(m, kStatePosition | kStateCurrent, s));
  EXPECT_EQ(m.module, 12);
  EXPECT_EQ(s.position_deg, 90.0F);
  EXPECT_EQ(s.current_A, 0.25F);
  EXPECT_EQ(s.flags, 0x81);
}

TEST(SmpProtocol, SingleFramesDecode) {
  FrameParser parser(Origin::kModule, 12, 5);
  Message m;
  ASSERT_EQ(parser.feed(frame(0x70C, {0x03, 0x92, 0x4F, 0x4B}), m), FeedResult::kMessage);
  EXPECT_TRUE(isOk(m, Command::kReference));
  EXPECT_FALSE(isOk(m, Command::kAck));
  ASSERT_EQ(parser.feed(frame(0x70E, {0x02, 0xB0, 0x06}), m), FeedResult::kMessage);
  std::uint8_t command = 0;
  std::uint8_t code = 0;
  ASSERT_TRUE(decodeFailure(m, command, code));
  EXPECT_EQ(m.module, 14);
  EXPECT_EQ(command, 0xB0);
  EXPECT_EQ(code, 0x06);
  ASSERT_EQ(parser.feed(frame(0x30C, {0x02, 0x88, 0xD9}), m), FeedResult::kMessage);
  EXPECT_EQ(m.origin, Origin::kDiagnosis);
  ASSERT_TRUE(decodeFailure(m, command, code));
  EXPECT_EQ(command, 0x88);
  EXPECT_EQ(code, 0xD9);
  // MOVE_POS reply: estimated time 0.25 s.
  ASSERT_EQ(parser.feed(frame(0x710, {0x05, 0xB0, 0x00, 0x00, 0x80, 0x3E}), m),
            FeedResult::kMessage);
  float t = 0;
  ASSERT_TRUE(decodeMovePosReply(m, t));
  EXPECT_EQ(t, 0.25F);
  // The host side: MOVE_POS 45 deg and GET_STATE 0.01 s, mode 5.
  FrameParser modules(Origin::kHost, 12, 5);
  ASSERT_EQ(modules.feed(frame(0x50C, {0x05, 0xB0, 0x00, 0x00, 0x34, 0x42}), m),
            FeedResult::kMessage);
  float p = 0;
  ASSERT_TRUE(decodeMovePos(m, p));
  EXPECT_EQ(p, 45.0F);
  ASSERT_EQ(modules.feed(frame(0x50C, {0x06, 0x95, 0x0A, 0xD7, 0x23, 0x3C, 0x05}), m),
            FeedResult::kMessage);
  float period = 0;
  std::uint8_t mode = 0;
  ASSERT_TRUE(decodeGetState(m, period, mode));
  EXPECT_EQ(period, 0.01F);
  EXPECT_EQ(mode, 0x05);
}

TEST(SmpProtocol, MalformedFramesAreCountedAndDropped) {
  FrameParser parser(Origin::kModule, 12, 5);
  Message m;
  auto dropped = [&](const can_frame& f) { return parser.feed(f, m) == FeedResult::kDropped; };
  EXPECT_TRUE(dropped(frame(0x50C, {0x01, 0x8B})));              // host's id: foreign here
  EXPECT_TRUE(dropped(frame(0x70B, {0x03, 0x8B, 0x4F, 0x4B})));  // module 11: not ours
  EXPECT_TRUE(dropped(frame(0x711, {0x03, 0x8B, 0x4F, 0x4B})));  // module 17: not ours
  EXPECT_TRUE(dropped(frame(0x123, {0x01, 0x00})));              // not SMP at all
  EXPECT_EQ(parser.counters().foreign_id, 4u);
  can_frame rtr = frame(0x70C, {});
  rtr.can_id |= CAN_RTR_FLAG;
  EXPECT_TRUE(dropped(rtr));
  can_frame eff = frame(0x70C, {0x01, 0x8B});
  eff.can_id |= CAN_EFF_FLAG;
  EXPECT_TRUE(dropped(eff));
  can_frame long_len = frame(0x70C, {0x01, 0x8B});
  long_len.len = 9;
  EXPECT_TRUE(dropped(long_len));
  EXPECT_EQ(parser.counters().bad_frame, 3u);
  EXPECT_TRUE(dropped(frame(0x70C, {})));                              // no D-Len
  EXPECT_TRUE(dropped(frame(0x70C, {0x00, 0x8B})));                    // D-Len 0
  EXPECT_TRUE(dropped(frame(0x70C, {0x05, 0xB0, 0x00})));              // D-Len 5 in 3 bytes
  EXPECT_TRUE(dropped(frame(0x70C, {0x02, 0xB0, 0x00, 0x00})));        // D-Len 2 in 4 bytes
  EXPECT_TRUE(dropped(frame(0x70C, {0x08, 0xB0, 1, 2, 3, 4, 5, 6})));  // D-Len 8 unfragmented
  EXPECT_EQ(parser.counters().bad_length, 5u);
  EXPECT_TRUE(dropped(frame(0x70C, {0x03, 0x86, 1, 2, 3})));           // END, no START
  EXPECT_TRUE(dropped(frame(0x70C, {0x09, 0x85, 1, 2, 3, 4, 5, 6})));  // MIDDLE, no START
  EXPECT_EQ(parser.counters().fragment_orphan, 2u);
  EXPECT_TRUE(dropped(frame(0x70C, {0x41, 0x84, 1, 2, 3, 4, 5, 6})));  // D-Len 65 > 64
  EXPECT_EQ(parser.counters().too_long, 1u);
  EXPECT_TRUE(dropped(frame(0x70C, {0x07, 0x84, 1, 2, 3, 4, 5, 6})));  // START of D-Len 7
  EXPECT_TRUE(dropped(frame(0x70C, {0x0B, 0x84, 1, 2, 3})));           // START not full
  EXPECT_EQ(parser.counters().bad_length, 7u);
  // A START, then an END whose remaining count (2) is not the 5 bytes due.
  EXPECT_EQ(parser.feed(frame(0x70C, {0x0B, 0x84, 0x95, 0, 0, 0, 0, 0}), m), FeedResult::kFragment);
  EXPECT_TRUE(dropped(frame(0x70C, {0x02, 0x86, 1, 2})));
  // The partial message is gone: a right END now is an orphan.
  EXPECT_TRUE(dropped(frame(0x70C, {0x05, 0x86, 1, 2, 3, 4, 5})));
  // A START, a MIDDLE where only 5 bytes are left (it must be an END).
  EXPECT_EQ(parser.feed(frame(0x70C, {0x0B, 0x84, 0x95, 0, 0, 0, 0, 0}), m), FeedResult::kFragment);
  EXPECT_TRUE(dropped(frame(0x70C, {0x05, 0x85, 1, 2, 3, 4, 5, 6})));
  // An END with the right count but the wrong size.
  EXPECT_EQ(parser.feed(frame(0x70C, {0x0B, 0x84, 0x95, 0, 0, 0, 0, 0}), m), FeedResult::kFragment);
  EXPECT_TRUE(dropped(frame(0x70C, {0x05, 0x86, 1, 2, 3})));
  EXPECT_EQ(parser.counters().fragment_broken, 3u);
  EXPECT_EQ(parser.counters().fragment_orphan, 3u);
  // A START replacing an unfinished one is counted and the new message completes.
  EXPECT_EQ(parser.feed(frame(0x70C, {0x0B, 0x84, 0x95, 0, 0, 0, 0, 0}), m), FeedResult::kFragment);
  EXPECT_EQ(parser.feed(frame(0x70C, {0x0B, 0x84, 0x95, 0x00, 0x00, 0xB4, 0x42, 0x00}), m),
            FeedResult::kFragment);
  EXPECT_EQ(parser.counters().fragment_aborted, 1u);
  ASSERT_EQ(parser.feed(frame(0x70C, {0x05, 0x86, 0x00, 0x80, 0x3E, 0x81, 0x00}), m),
            FeedResult::kMessage);
  ModuleState s;
  ASSERT_TRUE(decodeState(m, kStatePosition | kStateCurrent, s));
  EXPECT_EQ(s.position_deg, 90.0F);
  EXPECT_EQ(parser.counters().messages, 1u);
}

TEST(SmpProtocol, DecodersRejectWrongLengths) {
  Message m = makeMovePos(12, 1.0F);
  float f = 0;
  m.d_len = 4;
  EXPECT_FALSE(decodeMovePos(m, f));
  m = makeOk(12, Command::kAck);
  m.body[2] = 'X';
  EXPECT_FALSE(isOk(m, Command::kAck));
  std::uint8_t a = 0;
  std::uint8_t b = 0;
  EXPECT_FALSE(decodeFailure(makeOk(12, Command::kAck), a, b));
  ModuleState s;
  EXPECT_FALSE(decodeState(makeOk(12, Command::kGetState), kStatePosition, s));
  EXPECT_EQ(stateDLen(0), 3u);
  EXPECT_EQ(stateDLen(kStatePosition | kStateCurrent), 11u);
  EXPECT_EQ(stateDLen(0x07), 15u);
  EXPECT_EQ(framesFor(7), 1u);
  EXPECT_EQ(framesFor(8), 2u);
  EXPECT_EQ(framesFor(12), 2u);
  EXPECT_EQ(framesFor(13), 3u);
  EXPECT_EQ(framesFor(64), 11u);
  EXPECT_EQ(framesFor(65), 0u);
  EXPECT_EQ(framesFor(0), 0u);
}

TEST(SmpProtocol, EveryLengthRoundTrips) {
  for (std::size_t d_len = 1; d_len <= kMaxDLen; ++d_len) {
    Message m;
    m.module = 20;
    m.origin = Origin::kModule;
    m.d_len = static_cast<std::uint8_t>(d_len);
    for (std::size_t k = 0; k < d_len; ++k) m.body[k] = static_cast<std::uint8_t>(0x10 + k);
    m.body[0] = 0x95;
    std::array<can_frame, kMaxFrames> out{};
    const std::size_t n = encodeMessage(m, out);
    ASSERT_EQ(n, framesFor(d_len)) << d_len;
    FrameParser parser(Origin::kModule, 20, 1);
    Message back;
    for (std::size_t k = 0; k + 1 < n; ++k)
      ASSERT_EQ(parser.feed(out[k], back), FeedResult::kFragment);
    ASSERT_EQ(parser.feed(out[n - 1], back), FeedResult::kMessage) << d_len;
    EXPECT_EQ(back.d_len, m.d_len);
    EXPECT_EQ(back.body, m.body);
  }
}

TEST(SmpProtocol, HandUri) {
  HandUriParse p = parseHandUri("smp+can://can0?module=12", 5);
  ASSERT_TRUE(p.ok) << p.error;
  EXPECT_EQ(p.uri.interface, "can0");
  EXPECT_EQ(p.uri.first_module, 12);
  EXPECT_EQ(p.uri.period_ms, 10u);
  EXPECT_EQ(p.uri.timeout_ms, 0u);
  p = parseHandUri("smp+can://vcan0/?module=251&period_ms=5&timeout_ms=250", 5);
  ASSERT_TRUE(p.ok) << p.error;
  EXPECT_EQ(p.uri.interface, "vcan0");
  EXPECT_EQ(p.uri.first_module, 251);
  EXPECT_EQ(p.uri.period_ms, 5u);
  EXPECT_EQ(p.uri.timeout_ms, 250u);
  for (const char* bad :
       {"smp+can://can0", "smp+can://?module=1", "can://can0?module=1", "smp+can://can0?module=0",
        "smp+can://can0?module=252", "smp+can://can0?module=12&module=13",
        "smp+can://can0?module=x", "smp+can://can0?module=12&speed=1",
        "smp+can://can0?module=12&period_ms=0", "smp+can://a/b?module=12",
        "smp+can://abcdefghijklmnop?module=1", "smp+can://can0?module"}) {
    p = parseHandUri(bad, 5);
    EXPECT_FALSE(p.ok) << bad;
    EXPECT_NE(p.error.find(bad), std::string::npos) << p.error;
  }
}

TEST(SmpProtocol, HandUriOverAUnixSocket) {
  HandUriParse p = parseHandUri("smp+unix:///tmp/sih.sock?module=12&period_ms=5", 5);
  ASSERT_TRUE(p.ok) << p.error;
  EXPECT_EQ(p.uri.transport, HandUri::Transport::kUnix);
  EXPECT_EQ(p.uri.socket_path, "/tmp/sih.sock");
  EXPECT_EQ(p.uri.first_module, 12);
  EXPECT_EQ(p.uri.period_ms, 5u);
  EXPECT_EQ(parseHandUri("smp+can://can0?module=12", 5).uri.transport, HandUri::Transport::kCan);
  // sun_path holds 108 bytes with the terminator: a 107-byte path is the longest.
  const std::string longest = "/" + std::string(106, 'a');
  EXPECT_TRUE(parseHandUri("smp+unix://" + longest + "?module=1", 5).ok);
  const struct {
    std::string uri;
    const char* part;
  } bad[] = {
      {"smp+unix:///tmp/sih.sock", "module=ID is required"},
      {"smp+unix://tmp/sih.sock?module=12", "host 'tmp'"},
      {"smp+unix://?module=12", "path: missing"},
      {"smp+unix://" + longest + "a?module=1", "longer than 107 bytes"},
      {"smp+unix:///s?module=12&speed=1", "unknown query key 'speed'"},
      {"smp+unix:///s?module=252", "module must be an id 1..251"},
  };
  for (const auto& b : bad) {
    p = parseHandUri(b.uri, 5);
    EXPECT_FALSE(p.ok) << b.uri;
    EXPECT_NE(p.error.find(b.uri), std::string::npos) << p.error;
    EXPECT_NE(p.error.find(b.part), std::string::npos) << p.error;
    EXPECT_NE(p.error.find("expected smp+unix://PATH?module=ID"), std::string::npos) << p.error;
  }
}

}  // namespace
}  // namespace hil::drivers::smp
