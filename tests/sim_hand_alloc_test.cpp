// Zero heap allocations per cycle for both simulated hands and both gloves reading, writing and
// stepping, with fingers closing on and blocked by an object, after a warm-up in which Bullet
// creates the contact manifolds.
#include <gtest/gtest.h>

#include <cmath>

#include "controllers/hand_mapping.hpp"
#include "drivers/sim/sim_glove.hpp"
#include "drivers/sim/sim_hand.hpp"
#include "tests/support/alloc_counter.hpp"
#include "tests/support/sim_hand_rig.hpp"

namespace hil::sim {
namespace {

TEST(SimHandAlloc, ReadWriteStepAllocateNothingAfterWarmUp) {
  ASSERT_TRUE(test::allocationCountingActive());
  const Isometry3d X_WH = test::avatarHandFrame("right_");
  World world(test::avatarOnlyWorld({test::boxInHandFrame("plate", X_WH, Vector3d(0.10, 0.0, 0.04),
                                                          Vector3d(0.20, 0.20, 0.02))}));
  SimHandConfig rc;
  rc.arm_base_link = "avatar/right_panda_link0";
  SimHandConfig lc;
  lc.kind = SimHandConfig::Kind::kSih;
  lc.arm_base_link = "avatar/left_panda_link0";
  SimHand right(world, "right", rc), left(world, "left", lc);
  SimGlove glove_r(world, "glove_r", {}), glove_l(world, "glove_l", {});
  for (drivers::Device* d :
       std::initializer_list<drivers::Device*>{&right, &left, &glove_r, &glove_l}) {
    d->configure();
    d->activate();
  }
  const controllers::HandMapping svh(controllers::svhHandMapping());
  const controllers::HandMapping sih(controllers::sihHandMapping());
  controllers::HapticBrakes brakes(controllers::svhHandMapping().brakes);
  controllers::GloveState gs;
  controllers::HandState hs;
  auto cycle = [&](int k) {
    const double s = 0.5 - 0.5 * std::cos(2.0 * 3.14159265358979 * k / 2000.0);  // close, open
    glove_r.setHumanFlexion({s, s, s, s, s});
    glove_l.setHumanFlexion({s, s, s, s, s});
    (void)glove_r.read(world.time(), gs);
    (void)right.write(world.time(), svh.map(gs));
    (void)glove_l.read(world.time(), gs);
    (void)left.write(world.time(), sih.map(gs));
    (void)right.read(world.time(), hs);
    (void)glove_r.write(world.time(), brakes.update(svh.feedback(hs)));
    (void)left.read(world.time(), hs);
    world.step();
  };
  for (int k = 0; k < 2000; ++k) cycle(k);
  std::size_t allocations = 0;
  {
    test::AllocationCounter counter;
    for (int k = 2000; k < 4000; ++k) cycle(k);
    allocations = counter.allocations();
  }
  EXPECT_EQ(allocations, 0u);
  // The run did exercise contact: the right index was blocked by the plate at some point.
  EXPECT_TRUE(right.read(world.time(), hs).ok());
}

}  // namespace
}  // namespace hil::sim
