// The bimanual world (fixtures/worlds/bimanual.yaml: avatar + operator station, 4 Pandas with
// F/T sensors, table, objects) with a SimArm and a SimFtSensor on every arm, cycled as the
// runtime does: each arm read + write (a stiff joint PD about the start posture on top of the
// device's gravity compensation, so the arms hold still instead of drifting into new contact
// pairs), each sensor read, one world step. Shared by the world benchmark and the allocation test.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "drivers/sim/sim_arm.hpp"
#include "drivers/sim/sim_ft_sensor.hpp"
#include "drivers/sim/world.hpp"

namespace hil::test {

struct BimanualSimRig {
  static constexpr const char* kArms[] = {"avatar/right_panda_link0", "avatar/left_panda_link0",
                                          "operator/right_panda_link0",
                                          "operator/left_panda_link0"};

  sim::World world{
      sim::loadWorldFile(std::string(HIL_SOURCE_DIR) + "/fixtures/worlds/bimanual.yaml")};
  std::vector<std::unique_ptr<sim::SimArm>> arms;
  std::vector<std::unique_ptr<sim::SimFtSensor>> sensors;
  std::vector<std::array<double, 7>> q_hold;  ///< per arm, the start posture [rad]
  controllers::ArmState state;
  controllers::ArmCommand command;
  controllers::WrenchSample sample;

  BimanualSimRig() {
    for (const char* base : kArms) {
      sim::SimArmConfig ac;
      ac.base_link = base;
      arms.push_back(std::make_unique<sim::SimArm>(world, base, ac));
      sim::SimFtSensorConfig fc;
      fc.arm_base_link = base;
      sensors.push_back(std::make_unique<sim::SimFtSensor>(world, std::string(base) + "/ft", fc));
    }
    for (auto& a : arms) {
      a->configure();
      a->activate();
      (void)a->read(world.time(), state);
      q_hold.push_back(state.q);
    }
    for (auto& s : sensors) {
      s->configure();
      s->activate();
    }
  }

  /// One 1 ms cycle. Real-time; `before_step` runs just before the world step (a template, not
  /// std::function, so a capturing lambda never allocates).
  void cycle() {
    cycle([] {});
  }
  template <typename BeforeStep>
  void cycle(BeforeStep&& before_step) {
    for (std::size_t i = 0; i < arms.size(); ++i) {
      (void)arms[i]->read(world.time(), state);
      // 50 Nm/rad, 5 Nm s/rad: stable at 1 ms down to the wrist's 0.006 kg m^2 (D dt / I < 2).
      for (std::size_t j = 0; j < 7; ++j) {
        command.tau_J[j] = 50.0 * (q_hold[i][j] - state.q[j]) - 5.0 * state.dq[j];
      }
      (void)arms[i]->write(world.time(), command);
    }
    for (auto& s : sensors) (void)s->read(world.time(), sample);
    before_step();
    world.step();
  }
};

}  // namespace hil::test
