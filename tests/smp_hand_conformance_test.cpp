// The hand conformance suite for SmpHand against SmpEmulator over a SOCK_SEQPACKET socket pair
// carrying 16-byte CAN frames, in wall time. (On a machine with vcan0 the same driver would be
// pointed at "smp+can://vcan0?module=12" with a module-side process on the bus.)
#include <time.h>

#include <memory>

#include "drivers/smp/smp_emulator.hpp"
#include "drivers/smp/smp_hand.hpp"
#include "tests/hand_conformance.hpp"

namespace hil::test {
namespace {

controllers::TimeNs monotonicNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<controllers::TimeNs>(ts.tv_sec) * controllers::kNsPerSecond + ts.tv_nsec;
}

/// Five emulated modules (ids 12..16, power-on 20 deg from the open stop, 360 deg/s) and the
/// driver on the other end of their socket pair.
class SmpRig final : public HandRig {
 public:
  SmpRig() : emulator_(std::make_unique<drivers::smp::SmpEmulator>()) {
    drivers::SmpHandConfig c;
    c.uri = "smp+can://socketpair?module=12";
    c.transport_fd = emulator_->takeHostFd();
    hand_ = std::make_unique<drivers::SmpHand>("smp/hand", c);
  }
  ~SmpRig() override { hand_.reset(); }

  drivers::Hand& hand() override { return *hand_; }
  controllers::TimeNs now() override { return monotonicNs(); }
  void advance(controllers::TimeNs dt) override {
    const timespec ts{static_cast<time_t>(dt / controllers::kNsPerSecond),
                      static_cast<long>(dt % controllers::kNsPerSecond)};
    nanosleep(&ts, nullptr);
  }
  // Positions travel as float degrees: 90 deg has a float step of 8e-6 deg (1.3e-7 rad); the
  // emulator reaches the target exactly, so what is left is the 10 ms state period's lag.
  double tolerance() const override { return 1e-4; }
  // 90 deg at 360 deg/s is 0.25 s; 1 ms cycles that oversleep and a 10 ms state period: 1.5 s.
  controllers::TimeNs settleTime() const override { return 1'500'000'000; }
  void disconnect() override { emulator_->stop(); }

 private:
  std::unique_ptr<drivers::smp::SmpEmulator> emulator_;
  std::unique_ptr<drivers::SmpHand> hand_;
};

struct SmpRigFactory {
  static std::unique_ptr<HandRig> make() { return std::make_unique<SmpRig>(); }
};

using Factories = ::testing::Types<SmpRigFactory>;
INSTANTIATE_TYPED_TEST_SUITE_P(Smp, HandConformance, Factories);

}  // namespace
}  // namespace hil::test
