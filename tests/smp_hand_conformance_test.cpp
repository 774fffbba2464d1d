// The hand conformance suite for SmpHand against SmpEmulator over a SOCK_SEQPACKET socket pair
// carrying 16-byte CAN frames, in wall time. (On a machine with vcan0 the same driver would be
// pointed at "smp+can://vcan0?module=12" with a module-side process on the bus.)
#include <memory>

#include "drivers/smp/smp_emulator.hpp"
#include "drivers/smp/smp_hand.hpp"
#include "tests/support/emulated_hand_rig.hpp"

namespace hil::test {
namespace {

/// Five emulated modules (ids 12..16, power-on 20 deg from the open stop, 360 deg/s) and the
/// driver on the other end of their socket pair.
class SmpRig final : public EmulatedHandRig<drivers::smp::SmpEmulator, drivers::SmpHand> {
 public:
  SmpRig() {
    drivers::SmpHandConfig c;
    c.uri = "smp+can://socketpair?module=12";
    c.transport_fd = emulator_->takeHostFd();
    hand_ = std::make_unique<drivers::SmpHand>("smp/hand", c);
  }

  // Positions travel as float degrees: 90 deg has a float step of 8e-6 deg (1.3e-7 rad); the
  // emulator reaches the target exactly, so what is left is the 10 ms state period's lag.
  double tolerance() const override { return 1e-4; }
  // 90 deg at 360 deg/s is 0.25 s; 1 ms cycles that oversleep and a 10 ms state period: 1.5 s.
  controllers::TimeNs settleTime() const override { return 1'500'000'000; }
};

using Factories = ::testing::Types<RigFactory<SmpRig>>;
INSTANTIATE_TYPED_TEST_SUITE_P(Smp, HandConformance, Factories);

}  // namespace
}  // namespace hil::test
