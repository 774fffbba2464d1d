// The wall-time loop the SMP and SVH allocation tests count over: a real hand driver called as
// the bench's 1 ms loop calls it. (Kept apart from the conformance rig, whose header registers
// the typed suite that an allocation test does not instantiate.)
#pragma once

#include "controllers/device_types.hpp"
#include "drivers/monotonic_clock.hpp"

namespace hil::test {

/// Every 1 ms for `ms` ms: write `cmd` (when `write`), read, and move channel 2's target between
/// 0.5 and 0.9 every 100 cycles so something keeps moving. Returns the number of non-Ok reads.
template <typename Driver>
int loopHandFor(Driver& hand, controllers::HandCommand& cmd, int ms, bool write = true) {
  int not_ok = 0;
  controllers::HandState s;
  for (int i = 0; i < ms; ++i) {
    if (write) (void)hand.write(drivers::monotonicNs(), cmd);
    not_ok += !hand.read(drivers::monotonicNs(), s).ok();
    cmd.position_d[2] = 0.5 + 0.4 * ((i / 100) % 2);
    drivers::sleepNs(1'000'000);
  }
  return not_ok;
}

}  // namespace hil::test
