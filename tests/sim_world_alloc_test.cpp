// Zero heap allocations per world step, with the bimanual world (4 arms, table, objects) and
// every arm and F/T sensor reading and writing, after a warm-up in which Bullet sizes its
// caches (contact manifolds, pair cache, solver pools).
#include <gtest/gtest.h>

#include "tests/support/alloc_counter.hpp"
#include "tests/support/bimanual_sim_rig.hpp"

namespace hil::sim {
namespace {

TEST(SimWorldAlloc, StepAllocatesNothingAfterWarmUp) {
  ASSERT_TRUE(test::allocationCountingActive());
  test::BimanualSimRig rig;
  World& world = rig.world;
  ASSERT_EQ(world.armCount(), 4);
  const BodyId cube = world.body("cube");
  auto cycle = [&](int i) {
    rig.cycle([&] {
      if (i % 500 < 50) {  // a scripted push now and then
        world.applyExternalForce(cube, Vector3d(0.3, 0.0, 0.0), world.pose(cube).translation());
      }
    });
  };
  for (int i = 0; i < 1000; ++i) cycle(i);
  std::size_t allocations = 0;
  {
    test::AllocationCounter counter;
    for (int i = 1000; i < 2000; ++i) cycle(i);
    allocations = counter.allocations();
  }
  EXPECT_EQ(allocations, 0u);
  for (auto& a : rig.arms) {
    ASSERT_TRUE(a->read(world.time(), rig.state).ok());
    EXPECT_EQ(rig.state.robot_mode, controllers::RobotMode::kMove) << a->name();
  }
}

}  // namespace
}  // namespace hil::sim
