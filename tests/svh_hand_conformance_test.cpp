// The hand conformance suite for SvhHand against SvhEmulator over a pseudo-terminal, in wall
// time.
#include <memory>
#include <string>

#include "drivers/svh/svh_emulator.hpp"
#include "drivers/svh/svh_hand.hpp"
#include "tests/support/emulated_hand_rig.hpp"

namespace hil::test {
namespace {

/// An emulated SVH (default hard stops, 1000 ticks/ms) and the driver on its pty.
class SvhRig final : public EmulatedHandRig<drivers::svh::SvhEmulator, drivers::SvhHand> {
 public:
  SvhRig() {
    drivers::SvhHandConfig c;
    c.uri = "svh://" + emulator_->slavePath();
    hand_ = std::make_unique<drivers::SvhHand>("svh/hand", c);
  }

  // One tick is at most 1.33 rad / 45000 = 3e-5 rad; the emulator reaches its target exactly.
  double tolerance() const override { return 1e-4; }
  // The longest range, 170000 ticks at 1000 ticks/ms, is 170 ms; with 1 ms loop cycles (each
  // a sleep that overshoots) 1 s is ample.
  controllers::TimeNs settleTime() const override { return 1'000'000'000; }
};

using Factories = ::testing::Types<RigFactory<SvhRig>>;
INSTANTIATE_TYPED_TEST_SUITE_P(Svh, HandConformance, Factories);

}  // namespace
}  // namespace hil::test
