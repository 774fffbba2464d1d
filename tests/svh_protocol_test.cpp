// The SVH serial protocol (drivers/svh/svh_protocol.hpp) against frames written out by hand from
// the format in devices.md section 1, with checksums and tick conversions computed by hand
// (worked out in the comments).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "drivers/svh/svh_protocol.hpp"

namespace hil::drivers::svh {
namespace {

using Bytes = std::vector<std::uint8_t>;

// Header + 64-byte payload (the given bytes, then zeros) + the two checksums given by hand.
Bytes frameBytes(std::uint8_t index, std::uint8_t address, const Bytes& payload_head,
                 std::uint8_t checksum1, std::uint8_t checksum2) {
  Bytes b{0x4C, 0xAA, index, address, 0x40, 0x00};
  b.insert(b.end(), payload_head.begin(), payload_head.end());
  b.resize(6 + 64, 0x00);
  b.push_back(checksum1);
  b.push_back(checksum2);
  return b;
}

Bytes encode(const Frame& f) {
  Bytes out(kFrameSize + 8, 0xEE);
  const std::size_t n = encodeFrame(f, out);
  out.resize(n);
  return out;
}

std::vector<Frame> parseAll(StreamParser& parser, const Bytes& bytes) {
  std::vector<Frame> frames;
  parser.feed(bytes, [&](const Frame& f) { frames.push_back(f); });
  return frames;
}

TEST(SvhProtocol, AddressPacksCommandAndChannel) {
  EXPECT_EQ(makeAddress(Command::kSetTarget, 3), 0x31);
  EXPECT_EQ(makeAddress(Command::kGetPositionSettings, 8), 0x84);
  EXPECT_EQ(commandCode(0x84), 0x04);
  EXPECT_EQ(channelOf(0x84), 8);
  EXPECT_EQ(kFrameSize, 72u);
}

TEST(SvhProtocol, FirmwareRequestIsSeventyTwoBytesOfHeaderAndZeros) {
  // 4C AA | index 05 | address 0C | length 40 00 | 64 x 00 | sum 00 | xor 00
  EXPECT_EQ(encode(makeRequest(0x05, Command::kGetFirmwareInfo)),
            frameBytes(0x05, 0x0C, {}, 0x00, 0x00));
}

TEST(SvhProtocol, SetTargetOneChannel) {
  // Channel 3, -2 ticks = FE FF FF FF. sum = 0xFE + 3 * 0xFF = 1019 = 0x3FB -> 0xFB;
  // xor = FE ^ FF ^ FF ^ FF = FE ^ FF = 0x01.
  const Bytes expected = frameBytes(0x01, 0x31, {0xFE, 0xFF, 0xFF, 0xFF}, 0xFB, 0x01);
  EXPECT_EQ(encode(encodeTarget(0x01, 3, -2)), expected);
  StreamParser p;
  const std::vector<Frame> frames = parseAll(p, expected);
  ASSERT_EQ(frames.size(), 1u);
  std::int32_t t = 0;
  ASSERT_TRUE(decodeTarget(frames[0], t));
  EXPECT_EQ(t, -2);
  EXPECT_EQ(frames[0].channel(), 3);
  EXPECT_EQ(frames[0].command(), 0x01);
}

TEST(SvhProtocol, EnableControllersState) {
  // {pwm_fault 0x1F, pwm_otw 0x1F, pwm_reset 0x3FF, pwm_active 0x3FF, pos 1, cur 1}
  // = 1F 00 1F 00 FF 03 FF 03 01 00 01 00.
  // sum = 31 + 31 + 255 + 3 + 255 + 3 + 1 + 1 = 580 = 0x244 -> 0x44;
  // xor = (1F^1F) ^ (FF^03^FF^03) ^ (01^01) = 0x00.
  const Bytes expected = frameBytes(
      0x02, 0x09, {0x1F, 0x00, 0x1F, 0x00, 0xFF, 0x03, 0xFF, 0x03, 0x01, 0x00, 0x01, 0x00}, 0x44,
      0x00);
  const ControllerState s{0x1F, 0x1F, 0x3FF, 0x3FF, 1, 1};
  EXPECT_EQ(encode(encodeControllerState(0x02, Command::kSetControllerState, s)), expected);
  StreamParser p;
  const std::vector<Frame> frames = parseAll(p, expected);
  ASSERT_EQ(frames.size(), 1u);
  ControllerState back;
  ASSERT_TRUE(decodeControllerState(frames[0], back));
  EXPECT_EQ(back, s);
}

TEST(SvhProtocol, FeedbackAllDecodesPositionsThenCurrents) {
  // positions: ch0 = 1 (01 00 00 00), ch1 = -1 (FF FF FF FF), ch2 = 0x12345678 (78 56 34 12),
  // others 0; currents from byte 36: ch0 = 300 mA (2C 01), ch8 (bytes 52, 53) = -5 mA (FB FF).
  // sum = 1 + 4*255 + (0x78+0x56+0x34+0x12 = 276) + 0x2C + 0x01 + 0xFB + 0xFF = 1848 = 0x738
  //   -> 0x38; xor = 01 ^ 0 ^ (78^56^34^12 = 08) ^ 2C ^ 01 ^ FB ^ FF = 0x20.
  Bytes head(54, 0x00);
  head[0] = 0x01;
  for (int i = 4; i < 8; ++i) head[static_cast<std::size_t>(i)] = 0xFF;
  head[8] = 0x78;
  head[9] = 0x56;
  head[10] = 0x34;
  head[11] = 0x12;
  head[36] = 0x2C;
  head[37] = 0x01;
  head[52] = 0xFB;
  head[53] = 0xFF;
  const Bytes bytes = frameBytes(0x7F, 0x03, head, 0x38, 0x20);
  StreamParser p;
  const std::vector<Frame> frames = parseAll(p, bytes);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].index, 0x7F);
  FeedbackAll fb;
  ASSERT_TRUE(decodeFeedbackAll(frames[0], fb));
  EXPECT_EQ(fb.position_ticks[0], 1);
  EXPECT_EQ(fb.position_ticks[1], -1);
  EXPECT_EQ(fb.position_ticks[2], 0x12345678);
  EXPECT_EQ(fb.position_ticks[8], 0);
  EXPECT_EQ(fb.current_mA[0], 300);
  EXPECT_EQ(fb.current_mA[8], -5);
  // And back: the emulator's encoder writes the same bytes.
  EXPECT_EQ(encode(encodeFeedbackAll(0x7F, Command::kSetTargetAll, fb)), bytes);
}

TEST(SvhProtocol, TargetAllIsNineLittleEndianInt32) {
  std::array<std::int32_t, kChannels> t{};
  t[0] = 0x01020304;
  t[8] = -1;
  const Frame f = encodeTargetAll(9, t);
  const Bytes b = encode(f);
  ASSERT_EQ(b.size(), 72u);
  EXPECT_EQ(b[3], 0x03);
  EXPECT_EQ((Bytes{b[6], b[7], b[8], b[9]}), (Bytes{0x04, 0x03, 0x02, 0x01}));
  EXPECT_EQ((Bytes{b[6 + 32], b[6 + 33], b[6 + 34], b[6 + 35]}), (Bytes{0xFF, 0xFF, 0xFF, 0xFF}));
  EXPECT_EQ(b[6 + 36], 0x00);  // padding
  // sum = 4+3+2+1 + 4*255 = 1030 = 0x406 -> 0x06; xor = 04^03^02^01 ^ 0 = 0x04.
  EXPECT_EQ(b[70], 0x06);
  EXPECT_EQ(b[71], 0x04);
}

TEST(SvhProtocol, PositionSettingsAreTenLittleEndianFloats) {
  PositionSettings s;
  s.wmn = 1.0F;       // 0x3F800000 -> 00 00 80 3F
  s.dwmx = 25000.0F;  // 0x46C35000 -> 00 50 C3 46
  const Bytes b = encode(encodePositionSettings(0, Command::kSetPositionSettings, 2, s));
  EXPECT_EQ(b[3], 0x25);
  EXPECT_EQ((Bytes{b[6], b[7], b[8], b[9]}), (Bytes{0x00, 0x00, 0x80, 0x3F}));
  EXPECT_EQ((Bytes{b[14], b[15], b[16], b[17]}), (Bytes{0x00, 0x50, 0xC3, 0x46}));
  StreamParser p;
  const std::vector<Frame> frames = parseAll(p, b);
  ASSERT_EQ(frames.size(), 1u);
  PositionSettings back;
  ASSERT_TRUE(decodePositionSettings(frames[0], back));
  EXPECT_EQ(back.wmn, 1.0F);
  EXPECT_EQ(back.dwmx, 25000.0F);
  EXPECT_EQ(back.kd, 0.0F);

  CurrentSettings c;
  c.umn = -248.0F;
  c.umx = 248.0F;
  CurrentSettings cb;
  StreamParser p2;
  const std::vector<Frame> f2 =
      parseAll(p2, encode(encodeCurrentSettings(0, Command::kSetCurrentSettings, 1, c)));
  ASSERT_EQ(f2.size(), 1u);
  EXPECT_EQ(f2[0].address, 0x17);
  ASSERT_TRUE(decodeCurrentSettings(f2[0], cb));
  EXPECT_EQ(cb.umn, -248.0F);
  EXPECT_EQ(cb.umx, 248.0F);
}

TEST(SvhProtocol, FirmwareInfoAndEncoderScalings) {
  // "svh\0", major 2 (02 00), minor 3 (03 00), text "ok".
  // sum = 0x73+0x76+0x68 + 2 + 3 + 0x6F+0x6B = 115+118+104+5+111+107 = 560 = 0x230 -> 0x30;
  // xor = 73^76 = 05; ^68 = 6D; ^02 = 6F; ^03 = 6C; ^6F = 03; ^6B = 68.
  const Bytes b = frameBytes(0x00, 0x0C, {0x73, 0x76, 0x68, 0x00, 0x02, 0x00, 0x03, 0x00, 'o', 'k'},
                             0x30, 0x68);
  StreamParser p;
  const std::vector<Frame> frames = parseAll(p, b);
  ASSERT_EQ(frames.size(), 1u);
  FirmwareInfo info;
  ASSERT_TRUE(decodeFirmwareInfo(frames[0], info));
  EXPECT_EQ(std::string(info.svh.data(), 3), "svh");
  EXPECT_EQ(info.version_major, 2);
  EXPECT_EQ(info.version_minor, 3);
  EXPECT_EQ(std::string(info.text.data()), "ok");

  EncoderScalings s;
  s.scaling[4] = 0xA0B0C0D0;
  EncoderScalings back;
  StreamParser p2;
  const Bytes e = encode(encodeEncoderScalings(1, Command::kSetEncoderScalings, s));
  EXPECT_EQ((Bytes{e[6 + 16], e[6 + 17], e[6 + 18], e[6 + 19]}), (Bytes{0xD0, 0xC0, 0xB0, 0xA0}));
  const std::vector<Frame> f2 = parseAll(p2, e);
  ASSERT_EQ(f2.size(), 1u);
  ASSERT_TRUE(decodeEncoderScalings(f2[0], back));
  EXPECT_EQ(back.scaling[0], 1u);
  EXPECT_EQ(back.scaling[4], 0xA0B0C0D0u);
}

TEST(SvhProtocol, ShortPayloadIsNotDecoded) {
  // A zero-length feedback-all reply: a valid frame (sum and xor of nothing are 0) that no
  // decoder takes.
  const Bytes b{0x4C, 0xAA, 0x07, 0x02, 0x00, 0x00, 0x00, 0x00};
  StreamParser p;
  const std::vector<Frame> frames = parseAll(p, b);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].length, 0);
  FeedbackAll fb;
  EXPECT_FALSE(decodeFeedbackAll(frames[0], fb));
  ControllerState s;
  EXPECT_FALSE(decodeControllerState(frames[0], s));
  FirmwareInfo fi;
  EXPECT_FALSE(decodeFirmwareInfo(frames[0], fi));
}

TEST(SvhProtocol, ParserSkipsGarbageBeforeAFrame) {
  Bytes stream{0x01, 0x02, 0x4C, 0x00, 0xAA};  // 0x4C not followed by 0xAA: garbage too
  const Bytes frame = frameBytes(0x01, 0x31, {0xFE, 0xFF, 0xFF, 0xFF}, 0xFB, 0x01);
  stream.insert(stream.end(), frame.begin(), frame.end());
  StreamParser p;
  const std::vector<Frame> frames = parseAll(p, stream);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].address, 0x31);
  EXPECT_EQ(p.counters().garbage_bytes, 5u);
  EXPECT_EQ(p.counters().frames, 1u);
  EXPECT_EQ(p.pending(), 0u);
}

TEST(SvhProtocol, ParserRejectsLengthOverSixtyFourAndResyncs) {
  // Length 0x0041 = 65 > 64: rejected; its remaining 5 header bytes are then garbage.
  Bytes stream{0x4C, 0xAA, 0x00, 0x02, 0x41, 0x00};
  const Bytes frame = frameBytes(0x05, 0x0C, {}, 0x00, 0x00);
  stream.insert(stream.end(), frame.begin(), frame.end());
  StreamParser p;
  const std::vector<Frame> frames = parseAll(p, stream);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].index, 0x05);
  EXPECT_EQ(p.counters().bad_length, 1u);
  EXPECT_EQ(p.counters().garbage_bytes, 5u);
}

TEST(SvhProtocol, ParserRejectsBadChecksumsAndFindsTheNextFrame) {
  Bytes bad_sum = frameBytes(0x01, 0x31, {0xFE, 0xFF, 0xFF, 0xFF}, 0xFC, 0x01);  // sum is 0xFB
  Bytes bad_xor = frameBytes(0x02, 0x31, {0xFE, 0xFF, 0xFF, 0xFF}, 0xFB, 0x00);  // xor is 0x01
  const Bytes good = frameBytes(0x03, 0x31, {0xFE, 0xFF, 0xFF, 0xFF}, 0xFB, 0x01);
  Bytes stream = bad_sum;
  stream.insert(stream.end(), bad_xor.begin(), bad_xor.end());
  stream.insert(stream.end(), good.begin(), good.end());
  StreamParser p;
  const std::vector<Frame> frames = parseAll(p, stream);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].index, 0x03);
  EXPECT_EQ(p.counters().bad_checksum, 2u);
  // Each rejected frame: its sync byte dropped, the other 71 bytes skipped as garbage.
  EXPECT_EQ(p.counters().garbage_bytes, 2u * 71u);
}

TEST(SvhProtocol, AFrameCutShortDoesNotSwallowTheNext) {
  const Bytes first = frameBytes(0x01, 0x09, {0x1F, 0x00, 0x1F, 0x00}, 0x3E, 0x00);
  const Bytes second = frameBytes(0x02, 0x0C, {}, 0x00, 0x00);
  Bytes stream(first.begin(), first.begin() + 30);  // the line dropped the rest
  stream.insert(stream.end(), second.begin(), second.end());
  StreamParser p;
  const std::vector<Frame> frames = parseAll(p, stream);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].index, 0x02);
  EXPECT_EQ(frames[0].address, 0x0C);
  EXPECT_EQ(p.counters().bad_checksum, 1u);
}

TEST(SvhProtocol, FramesSplitAtEveryPointAreReassembled) {
  const Bytes a = frameBytes(0x01, 0x31, {0xFE, 0xFF, 0xFF, 0xFF}, 0xFB, 0x01);
  const Bytes b = frameBytes(0x02, 0x0C, {}, 0x00, 0x00);
  Bytes stream = a;
  stream.insert(stream.end(), b.begin(), b.end());
  for (std::size_t cut = 0; cut <= stream.size(); ++cut) {
    StreamParser p;
    std::vector<Frame> frames =
        parseAll(p, Bytes(stream.begin(), stream.begin() + static_cast<long>(cut)));
    const std::vector<Frame> rest =
        parseAll(p, Bytes(stream.begin() + static_cast<long>(cut), stream.end()));
    frames.insert(frames.end(), rest.begin(), rest.end());
    ASSERT_EQ(frames.size(), 2u) << "cut at " << cut;
    EXPECT_EQ(frames[0].index, 0x01);
    EXPECT_EQ(frames[1].index, 0x02);
    EXPECT_EQ(p.counters().garbage_bytes, 0u);
  }
}

TEST(SvhProtocol, EncodeRefusesTooSmallBufferAndTooLongPayload) {
  std::array<std::uint8_t, 71> small{};
  EXPECT_EQ(encodeFrame(makeRequest(0, Command::kGetFeedbackAll), small), 0u);
  Frame f;
  f.length = 65;
  std::array<std::uint8_t, 128> big{};
  EXPECT_EQ(encodeFrame(f, big), 0u);
}

// Tick <-> rad, worked out by hand from ticks2rad = range / (max_off - min_off) * (-direction).
TEST(SvhProtocol, TickConversionThumbFlexion) {
  // Home settings: +1, min -175k, max -5k, idle -15k, 0.97 rad. Hard stop at +30000 ticks:
  // soft limits [-145000, 25000], idle 15000; 0 rad at max (25000);
  // ticks2rad = 0.97 / 170000 * -1.
  const HomeSettings& h = kChannelSpecs[0].home;
  const SoftLimits l = softLimitsFrom(30'000, h);
  EXPECT_EQ(l.min_ticks, -145'000);
  EXPECT_EQ(l.max_ticks, 25'000);
  EXPECT_EQ(l.idle_ticks, 15'000);
  EXPECT_DOUBLE_EQ(ticksToRadFactor(h), -0.97 / 170'000.0);
  // -60000: 85000 ticks from 0 rad = half the range = 0.485 rad.
  EXPECT_NEAR(ticksToRad(-60'000, l, h), 0.485, 1e-12);
  EXPECT_EQ(radToTicks(0.485, l, h), -60'000);
  EXPECT_EQ(ticksToRad(25'000, l, h), 0.0);
  EXPECT_EQ(ticksToRad(30'000, l, h), 0.0);  // beyond the soft stop: clamped at 0
  EXPECT_EQ(radToTicks(0.97, l, h), -145'000);
  // The URDF limit 0.9704 rad is 70 ticks past the soft limit: saturated.
  EXPECT_EQ(radToTicks(0.9704, l, h), -145'000);
  EXPECT_EQ(radToTicks(std::nan(""), l, h), 25'000);
}

TEST(SvhProtocol, TickConversionIndexProximalHasTheOtherDirection) {
  // -1, min 2k, max 42k, idle 8k, 0.8 rad. Hard stop at -30000: limits [-28000, 12000], idle
  // -22000; 0 rad at min; ticks2rad = 0.8 / 40000 * +1 = 2e-5 rad/tick.
  const HomeSettings& h = kChannelSpecs[3].home;
  const SoftLimits l = softLimitsFrom(-30'000, h);
  EXPECT_EQ(l.min_ticks, -28'000);
  EXPECT_EQ(l.max_ticks, 12'000);
  EXPECT_EQ(l.idle_ticks, -22'000);
  EXPECT_DOUBLE_EQ(ticksToRadFactor(h), 2e-5);
  EXPECT_EQ(radToTicks(0.4, l, h), -8'000);  // -28000 + 0.4 / 2e-5
  EXPECT_NEAR(ticksToRad(-8'000, l, h), 0.4, 1e-12);
  EXPECT_NEAR(ticksToRad(12'000, l, h), 0.8, 1e-12);
}

TEST(SvhProtocol, TickConversionFingerSpread) {
  // +1, min -47k, max -2k, idle -25k, 0.58 rad. Hard stop at 30000: limits [-17000, 28000],
  // idle 5000; 0.29 rad = half of 45000 ticks = 22500 below 28000 = 5500.
  const HomeSettings& h = kChannelSpecs[8].home;
  const SoftLimits l = softLimitsFrom(30'000, h);
  EXPECT_EQ(l.idle_ticks, 5'000);
  EXPECT_EQ(radToTicks(0.29, l, h), 5'500);
  EXPECT_DOUBLE_EQ(h.reset_factor, 0.4);
}

TEST(SvhProtocol, ChannelTableMatchesDevicesMd) {
  EXPECT_EQ(kChannelSpecs[0].name, "Thumb_Flexion");
  EXPECT_EQ(kChannelSpecs[8].name, "Finger_Spread");
  EXPECT_EQ(kChannelSpecs[3].current_limit_mA, 350);
  EXPECT_DOUBLE_EQ(kChannelSpecs[5].position_max_rad, 0.79849);
  EXPECT_EQ(kHomingOrder, (std::array<std::uint8_t, 9>{3, 5, 1, 0, 8, 4, 2, 6, 7}));
}

}  // namespace
}  // namespace hil::drivers::svh
