// SimGlove: angles from the human's flexion (worked out by hand from the mapping's human
// ranges), 200 Hz sampling, the brake stopping flexion within one sample, seeded noise, and the
// glove -> hand mapping closing both hands fully at flexion 1.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "controllers/hand_mapping.hpp"
#include "drivers/sim/sim_glove.hpp"
#include "tests/support/sim_hand_rig.hpp"

namespace hil::sim {
namespace {

using controllers::GloveCommand;
using controllers::GloveState;

struct GloveBench {
  explicit GloveBench(SimGloveConfig c = quietConfig()) : world(test::avatarOnlyWorld()) {
    glove = std::make_unique<SimGlove>(world, "glove", c);
    glove->configure();
    glove->activate();
  }
  ~GloveBench() { glove.reset(); }
  static SimGloveConfig quietConfig() {
    SimGloveConfig c;
    c.noise_rad = 0.0;
    return c;
  }
  void step() {
    world.step();
    EXPECT_TRUE(glove->read(world.time(), state).ok());
  }
  World world;
  std::unique_ptr<SimGlove> glove;
  GloveState state;
};

TEST(SimGlove, AnglesFollowTheHumansFlexionAt200Hz) {
  GloveBench b;
  b.glove->setHumanFlexion({0.5, 1.0, 0.0, 0.25, 1.0});
  b.glove->setHumanSpread(0.5);
  for (int k = 1; k <= 4; ++k) {  // no new sample before 5 ms
    b.step();
    EXPECT_EQ(b.state.time, 0);
    EXPECT_EQ(b.state.angle[5], 0.0);
  }
  b.step();
  EXPECT_EQ(b.state.time, 5'000'000);
  // thumb: opposition 0.5 x 1.0472, CMC and MCP 0.5 x 1.5708, IP 0.5 x 1.2217
  EXPECT_DOUBLE_EQ(b.state.angle[0], 0.5236);
  EXPECT_DOUBLE_EQ(b.state.angle[1], 0.7854);
  EXPECT_DOUBLE_EQ(b.state.angle[2], 0.7854);
  EXPECT_DOUBLE_EQ(b.state.angle[3], 0.61085);
  // index: spread 0.5 x 0.3491, flexion 1: 1.5708, 1.5708, 1.2217
  EXPECT_DOUBLE_EQ(b.state.angle[4], 0.17455);
  EXPECT_DOUBLE_EQ(b.state.angle[5], 1.5708);
  EXPECT_DOUBLE_EQ(b.state.angle[6], 1.5708);
  EXPECT_DOUBLE_EQ(b.state.angle[7], 1.2217);
  // middle open; ring 0.25: 0.3927, 0.3927, 0.305425
  EXPECT_DOUBLE_EQ(b.state.angle[9], 0.0);
  EXPECT_DOUBLE_EQ(b.state.angle[13], 0.3927);
  EXPECT_DOUBLE_EQ(b.state.angle[15], 0.305425);
  EXPECT_DOUBLE_EQ(b.glove->flexion()[3], 0.25);
}

TEST(SimGlove, FlexionOneClosesBothHandsFullyThroughTheMapping) {
  GloveBench b;
  b.glove->setHumanFlexion({1, 1, 1, 1, 1});
  for (int k = 0; k < 5; ++k) b.step();
  const controllers::HandMapping svh(controllers::svhHandMapping());
  const controllers::HandCommand c = svh.map(b.state);
  // The SVH's upper limits (spread stays 0: spread is not flexion).
  const std::array<double, 9> closed{0.9704,  0.9879,  1.334,   0.79849, 1.334,
                                     0.79849, 0.98175, 0.98175, 0.0};
  for (std::size_t i = 0; i < 9; ++i) EXPECT_DOUBLE_EQ(c.position_d[i], closed[i]) << i;
  const controllers::HandMapping sih(controllers::sihHandMapping());
  const controllers::HandCommand s = sih.map(b.state);
  for (std::size_t i = 0; i < 5; ++i) EXPECT_DOUBLE_EQ(s.position_d[i], 1.5708) << i;
  b.glove->setHumanFlexion({0, 0, 0, 0, 0});
  for (int k = 0; k < 5; ++k) b.step();
  const controllers::HandCommand open = svh.map(b.state);
  for (std::size_t i = 0; i < 9; ++i) EXPECT_EQ(open.position_d[i], 0.0) << i;
}

TEST(SimGlove, BrakeStopsFlexionWithinOneSampleAndLetsTheFingerOpen) {
  GloveBench b;
  // The human closes the index at 1 per second (0.005 per 5 ms sample).
  double human = 0.0;
  auto advance = [&](int ms) {
    for (int k = 0; k < ms; ++k) {
      human = std::min(1.0, human + 0.001);
      b.glove->setHumanFlexion({0, human, 0, 0, 0});
      b.step();
    }
  };
  advance(300);  // t = 300 ms: a sample was taken now, flexion 0.3
  EXPECT_NEAR(b.glove->flexion()[1], 0.3, 1e-12);
  advance(2);  // the brake is commanded between samples, at 302 ms
  GloveCommand brake;
  brake.brake[1] = true;
  ASSERT_TRUE(b.glove->write(b.world.time(), brake).ok());
  EXPECT_FALSE(b.state.brake_engaged[1]);
  advance(3);  // the next sample (305 ms) engages it where the finger is: 0.305
  EXPECT_TRUE(b.state.brake_engaged[1]);
  const double locked = b.glove->flexion()[1];
  EXPECT_NEAR(locked, 0.305, 1e-12);
  EXPECT_NEAR(b.glove->brakeLimit(1), 0.305, 1e-12);
  advance(500);  // the human pushes on to 0.805: the finger does not follow
  EXPECT_NEAR(human, 0.805, 1e-9);
  EXPECT_DOUBLE_EQ(b.glove->flexion()[1], locked);
  EXPECT_DOUBLE_EQ(b.state.angle[5], locked * 1.5708);
  // Opening is free while braked, and re-closing stops at the same limit.
  b.glove->setHumanFlexion({0, 0.1, 0, 0, 0});
  for (int k = 0; k < 5; ++k) b.step();
  EXPECT_DOUBLE_EQ(b.glove->flexion()[1], 0.1);
  b.glove->setHumanFlexion({0, 0.9, 0, 0, 0});
  for (int k = 0; k < 5; ++k) b.step();
  EXPECT_DOUBLE_EQ(b.glove->flexion()[1], locked);
  // Released: the next sample follows the human again.
  ASSERT_TRUE(b.glove->write(b.world.time(), GloveCommand{}).ok());
  for (int k = 0; k < 5; ++k) b.step();
  EXPECT_FALSE(b.state.brake_engaged[1]);
  EXPECT_DOUBLE_EQ(b.glove->flexion()[1], 0.9);
  // The other fingers were never braked.
  EXPECT_FALSE(b.state.brake_engaged[0]);
}

TEST(SimGlove, BrakeCommandsAreRefusedWhileInactive) {
  GloveBench b;
  b.glove->deactivate();
  GloveCommand brake;
  brake.brake[0] = true;
  EXPECT_EQ(b.glove->write(b.world.time(), brake).code, drivers::StatusCode::kRefused);
  EXPECT_TRUE(b.glove->read(b.world.time(), b.state).ok());  // still readable
}

std::vector<double> noiseRun(std::uint64_t seed) {
  SimGloveConfig c;
  c.seed = seed;
  c.noise_rad = 0.002;
  GloveBench b(c);
  std::vector<double> v;
  for (int k = 0; k < 5 * 500; ++k) {
    b.step();
    if (b.world.time() % 5'000'000 == 0)
      v.insert(v.end(), b.state.angle.begin(), b.state.angle.end());
  }
  return v;
}

TEST(SimGlove, NoiseIsSeededAndHasTheConfiguredSpread) {
  const auto a = noiseRun(11), a2 = noiseRun(11), c = noiseRun(12);
  EXPECT_EQ(a, a2);
  EXPECT_NE(a, c);
  // Human at rest (all angles 0): the samples are the noise. 500 samples x 20 angles: the
  // standard error of the std estimate is 0.002 / sqrt(2 x 10000) = 1.4e-5.
  double sum = 0.0, sq = 0.0;
  for (double x : a) {
    sum += x;
    sq += x * x;
  }
  const double n = static_cast<double>(a.size());
  EXPECT_NEAR(sum / n, 0.0, 1e-4);
  EXPECT_NEAR(std::sqrt(sq / n), 0.002, 1e-4);
}

}  // namespace
}  // namespace hil::sim
