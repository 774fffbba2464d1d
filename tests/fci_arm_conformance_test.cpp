// The arm conformance suite (tests/arm_conformance.hpp) for the FCI driver, compiled against the
// libfranka stand-in (tests/support/franka_shim/) and run self-clocked through FciArmRig.
#include "tests/arm_conformance.hpp"

#include "tests/support/fci_rig.hpp"

namespace hil::test {
namespace {

struct FciArmFactory {
  static std::unique_ptr<ArmRig> make() { return std::make_unique<FciArmRig>(); }
};

}  // namespace

using FciArmFactories = ::testing::Types<FciArmFactory>;
INSTANTIATE_TYPED_TEST_SUITE_P(FciArm, ArmConformance, FciArmFactories);

}  // namespace hil::test
