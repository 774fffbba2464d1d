// Zero heap allocations per world step, with the bimanual world (4 arms, table, objects) and
// every arm and F/T sensor reading and writing, after a warm-up in which Bullet sizes its
// caches (contact manifolds, pair cache, solver pools).
#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "drivers/sim/sim_arm.hpp"
#include "drivers/sim/sim_ft_sensor.hpp"
#include "tests/support/alloc_counter.hpp"

namespace hil::sim {
namespace {

TEST(SimWorldAlloc, StepAllocatesNothingAfterWarmUp) {
  ASSERT_TRUE(test::allocationCountingActive());
  World world(loadWorldFile(std::string(HIL_SOURCE_DIR) + "/fixtures/worlds/bimanual.yaml"));
  ASSERT_EQ(world.armCount(), 4);
  std::vector<std::unique_ptr<SimArm>> arms;
  std::vector<std::unique_ptr<SimFtSensor>> sensors;
  for (const char* base : {"avatar/right_panda_link0", "avatar/left_panda_link0",
                           "operator/right_panda_link0", "operator/left_panda_link0"}) {
    SimArmConfig ac;
    ac.base_link = base;
    arms.push_back(std::make_unique<SimArm>(world, std::string(base), ac));
    SimFtSensorConfig fc;
    fc.arm_base_link = base;
    sensors.push_back(std::make_unique<SimFtSensor>(world, std::string(base) + "/ft", fc));
  }
  for (auto& a : arms) {
    a->configure();
    a->activate();
  }
  for (auto& s : sensors) {
    s->configure();
    s->activate();
  }
  controllers::ArmState state;
  controllers::ArmCommand command;
  controllers::WrenchSample sample;
  const BodyId cube = world.body("cube");
  auto cycle = [&](int i) {
    for (auto& a : arms) {
      (void)a->read(world.time(), state);
      (void)a->write(world.time(), command);
    }
    for (auto& s : sensors) (void)s->read(world.time(), sample);
    if (i % 500 < 50) {  // a scripted push now and then
      world.applyExternalForce(cube, Vector3d(0.3, 0.0, 0.0), world.pose(cube).translation());
    }
    world.step();
  };
  for (int i = 0; i < 1000; ++i) cycle(i);
  std::size_t allocations = 0;
  {
    test::AllocationCounter counter;
    for (int i = 1000; i < 2000; ++i) cycle(i);
    allocations = counter.allocations();
  }
  EXPECT_EQ(allocations, 0u);
  for (auto& a : arms) {
    ASSERT_TRUE(a->read(world.time(), state).ok());
    EXPECT_EQ(state.robot_mode, controllers::RobotMode::kMove) << a->name();
  }
}

}  // namespace
}  // namespace hil::sim
