// The hand conformance suite for SvhHand against SvhEmulator over a pseudo-terminal, in wall
// time.
#include <time.h>

#include <memory>
#include <string>

#include "drivers/svh/svh_emulator.hpp"
#include "drivers/svh/svh_hand.hpp"
#include "tests/hand_conformance.hpp"

namespace hil::test {
namespace {

controllers::TimeNs monotonicNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<controllers::TimeNs>(ts.tv_sec) * controllers::kNsPerSecond + ts.tv_nsec;
}

/// An emulated SVH (default hard stops, 1000 ticks/ms) and the driver on its pty.
class SvhRig final : public HandRig {
 public:
  SvhRig() : emulator_(std::make_unique<drivers::svh::SvhEmulator>()) {
    drivers::SvhHandConfig c;
    c.uri = "svh://" + emulator_->slavePath();
    hand_ = std::make_unique<drivers::SvhHand>("svh/hand", c);
  }
  ~SvhRig() override { hand_.reset(); }  // the driver goes before its emulator

  drivers::Hand& hand() override { return *hand_; }
  controllers::TimeNs now() override { return monotonicNs(); }
  void advance(controllers::TimeNs dt) override {
    const timespec ts{static_cast<time_t>(dt / controllers::kNsPerSecond),
                      static_cast<long>(dt % controllers::kNsPerSecond)};
    nanosleep(&ts, nullptr);
  }
  // One tick is at most 1.33 rad / 45000 = 3e-5 rad; the emulator reaches its target exactly.
  double tolerance() const override { return 1e-4; }
  // The longest range, 170000 ticks at 1000 ticks/ms, is 170 ms; with 1 ms loop cycles (each
  // a sleep that overshoots) 1 s is ample.
  controllers::TimeNs settleTime() const override { return 1'000'000'000; }
  void disconnect() override { emulator_->stop(); }

 private:
  std::unique_ptr<drivers::svh::SvhEmulator> emulator_;
  std::unique_ptr<drivers::SvhHand> hand_;
};

struct SvhRigFactory {
  static std::unique_ptr<HandRig> make() { return std::make_unique<SvhRig>(); }
};

using Factories = ::testing::Types<SvhRigFactory>;
INSTANTIATE_TYPED_TEST_SUITE_P(Svh, HandConformance, Factories);

}  // namespace
}  // namespace hil::test
