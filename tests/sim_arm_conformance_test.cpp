// The arm conformance suite (tests/arm_conformance.hpp) for SimArm in the Bullet world.
#include "tests/arm_conformance.hpp"

#include "drivers/sim/sim_arm.hpp"

namespace hil::sim {
namespace {

class SimArmRig final : public test::ArmRig {
 public:
  SimArmRig() : world_(description()), arm_(world_, "sim/panda", SimArmConfig{}) {}

  drivers::Arm& arm() override { return arm_; }
  void cycle() override { world_.step(); }
  TimeNs now() override { return world_.time(); }
  void pushEndEffector(const std::array<double, 3>& f_O) override {
    // The arm stands at the world origin unrotated, so O = W.
    const Vector3d p_W = world_.pose(world_.body("hand_frame")).translation();
    world_.applyExternalForce(world_.body("hand_base"), Vector3d(f_O[0], f_O[1], f_O[2]), p_W);
  }

 private:
  static WorldDescription description() {
    WorldDescription d;
    AssemblyDescription a;
    a.urdf_path = std::string(HIL_SOURCE_DIR) + "/fixtures/urdf/panda_ft_hand.urdf";
    d.assemblies.push_back(a);
    return d;
  }
  World world_;
  SimArm arm_;
};

struct SimArmFactory {
  static std::unique_ptr<test::ArmRig> make() { return std::make_unique<SimArmRig>(); }
};

}  // namespace
}  // namespace hil::sim

namespace hil::test {
using SimArmFactories = ::testing::Types<sim::SimArmFactory>;
INSTANTIATE_TYPED_TEST_SUITE_P(SimArm, ArmConformance, SimArmFactories);
}  // namespace hil::test
