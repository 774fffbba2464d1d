// The hand conformance suite for the simulated hands: SimHand as a Schunk SVH on the avatar's
// right arm and as a Schunk SIH on its left, in simulated time.
#include <memory>
#include <string>

#include "drivers/sim/sim_hand.hpp"
#include "tests/hand_conformance.hpp"
#include "tests/support/sim_hand_rig.hpp"

namespace hil::test {
namespace {

template <sim::SimHandConfig::Kind K>
class SimHandRig final : public HandRig {
 public:
  SimHandRig() : world_(avatarOnlyWorld()) {
    sim::SimHandConfig c;
    c.kind = K;
    c.arm_base_link = K == sim::SimHandConfig::Kind::kSvh ? "avatar/right_panda_link0"
                                                          : "avatar/left_panda_link0";
    hand_ = std::make_unique<sim::SimHand>(world_, "sim/hand", c);
  }
  ~SimHandRig() override { hand_.reset(); }  // the hand goes before its world

  drivers::Hand& hand() override { return *hand_; }
  controllers::TimeNs now() override { return world_.time(); }
  void advance(controllers::TimeNs dt) override {
    for (controllers::TimeNs t = 0; t < dt; t += sim::kStepNs) world_.step();
  }
  // The channels reach their targets exactly (a rate-limited ramp), so only rounding is left.
  double tolerance() const override { return 1e-9; }
  // The slowest whole-range move: SVH thumb opposition, 0.9879 rad at 50000 ticks/s x
  // 0.99 rad / 145000 ticks = 0.3414 rad/s, i.e. 2.89 s. The SIH's take 1 s.
  controllers::TimeNs settleTime() const override { return 3'000'000'000; }
  // Current noise 2 mA (1 sigma): 5 sigma.
  double currentMargin() const override { return 0.010; }
  void disconnect() override { hand_->setConnected(false); }
  // Steps are exact, no scheduling slack is needed beyond one cycle.
  controllers::TimeNs slack() const override { return 2'000'000; }

 private:
  sim::World world_;
  std::unique_ptr<sim::SimHand> hand_;
};

struct SvhFactory {
  static std::unique_ptr<HandRig> make() {
    return std::make_unique<SimHandRig<sim::SimHandConfig::Kind::kSvh>>();
  }
};
struct SihFactory {
  static std::unique_ptr<HandRig> make() {
    return std::make_unique<SimHandRig<sim::SimHandConfig::Kind::kSih>>();
  }
};

using Factories = ::testing::Types<SvhFactory, SihFactory>;
INSTANTIATE_TYPED_TEST_SUITE_P(SimHand, HandConformance, Factories);

}  // namespace
}  // namespace hil::test
