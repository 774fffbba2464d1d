// Hand mapping and haptic brakes, against values worked out by hand from the tables.
#include "controllers/hand_mapping.hpp"

#include <gtest/gtest.h>

#include <random>

namespace hil::controllers {
namespace {

TEST(HandMapping, SvhChannelsFollowTheirGloveJointsLinearly) {
  const HandMapping svh(svhHandMapping());
  GloveState glove;
  glove.angle[gloveJoint(1, 1)] = 0.7854;  // index MCP at 45 deg: half of the 90 deg range
  glove.angle[gloveJoint(1, 2)] = 1.5708;  // index PIP fully bent
  glove.angle[gloveJoint(0, 0)] = 0.5236;  // thumb opposition 30 of 60 deg
  glove.angle[gloveJoint(4, 0)] = 0.1745;  // pinky spread 10 of 20 deg
  const HandCommand c = svh.map(glove);
  EXPECT_NEAR(c.position_d[3], 0.5 * 0.79849, 1e-4);  // Index_Finger_Proximal
  EXPECT_NEAR(c.position_d[2], 1.334, 1e-4);          // Index_Finger_Distal at its range end
  EXPECT_NEAR(c.position_d[1], 0.5 * 0.9879, 1e-4);   // Thumb_Opposition
  EXPECT_NEAR(c.position_d[8], 0.5 * 0.5829, 2e-4);   // Finger_Spread
  EXPECT_EQ(c.position_d[5], 0.0);                    // middle finger open
}

TEST(HandMapping, TargetsStayInsideEveryChannelRangeWhateverTheGloveSays) {
  const HandMappingConfig cfg = svhHandMapping();
  const HandMapping svh(cfg);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> angle(-1.0, 3.0);  // beyond any human range
  for (int trial = 0; trial < 1000; ++trial) {
    GloveState glove;
    for (double& a : glove.angle) a = angle(rng);
    const HandCommand c = svh.map(glove);
    for (std::size_t i = 0; i < cfg.channel_count; ++i) {
      ASSERT_GE(c.position_d[i], 0.0);
      ASSERT_LE(c.position_d[i], cfg.channels[i].channel_max);
    }
  }
  GloveState bad;
  bad.angle[gloveJoint(2, 1)] = std::nan("");
  EXPECT_EQ(svh.map(bad).position_d[5], 0.0);  // NaN opens, never NaN
}

TEST(HandMapping, SihRingAndLittleShareOneChannel) {
  const HandMapping sih(sihHandMapping());
  GloveState glove;
  glove.angle[gloveJoint(3, 1)] = 1.5708;
  EXPECT_NEAR(sih.map(glove).position_d[4], 1.5708, 1e-9);
  HandState hand;
  hand.channel_count = 5;
  hand.current[4] = -0.4;  // sign is direction, magnitude is load
  const FingerFeedback fb = sih.feedback(hand);
  EXPECT_DOUBLE_EQ(fb.current[3], 0.4);
  EXPECT_DOUBLE_EQ(fb.current[4], 0.4);
  EXPECT_DOUBLE_EQ(fb.current[1], 0.0);
}

TEST(HandMapping, FingerFeedbackIsTheLargerCurrentOfItsChannels) {
  const HandMapping svh(svhHandMapping());
  HandState hand;
  hand.channel_count = 9;
  hand.current = {0.05, -0.31, 0.12, -0.22, 0, 0, 0.19, 0, 0.45};
  const FingerFeedback fb = svh.feedback(hand);
  EXPECT_DOUBLE_EQ(fb.current[0], 0.31);  // thumb: max(|0.05|, |-0.31|)
  EXPECT_DOUBLE_EQ(fb.current[1], 0.22);  // index: max(|0.12|, |-0.22|)
  EXPECT_DOUBLE_EQ(fb.current[3], 0.19);  // ring
  EXPECT_DOUBLE_EQ(fb.current[4], 0.0);   // pinky; spread (0.45) drives no brake
}

TEST(HapticBrakes, SwitchWithHysteresis) {
  HapticBrakes brakes({{{0.2, 0.1}, {0.2, 0.1}, {0.2, 0.1}, {0.2, 0.1}, {0.2, 0.1}}});
  FingerFeedback fb;
  const auto index = [&](double i) {
    fb.current[1] = i;
    return brakes.update(fb).brake[1];
  };
  EXPECT_FALSE(index(0.15));  // below engage
  EXPECT_TRUE(index(0.21));   // crosses engage
  EXPECT_TRUE(index(0.15));   // between: stays on (hysteresis)
  EXPECT_TRUE(index(0.11));
  EXPECT_FALSE(index(0.09));                // below release
  EXPECT_FALSE(index(0.15));                // between: stays off
  EXPECT_FALSE(brakes.command().brake[0]);  // other fingers untouched
  fb.current[1] = std::nan("");
  EXPECT_FALSE(brakes.update(fb).brake[1]);  // a bad sample keeps the last decision
}

}  // namespace
}  // namespace hil::controllers
