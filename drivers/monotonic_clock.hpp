// The wall clock the real drivers and their emulators share: CLOCK_MONOTONIC in integer
// nanoseconds (the drivers stamp samples with it; their timeouts and emulators' send
// deadlines run on it). Real-time: noexcept, no allocation; the sleeps block by design.
#pragma once

#include <time.h>

#include <cerrno>

#include "controllers/device_types.hpp"

namespace hil::drivers {

/// CLOCK_MONOTONIC [ns].
[[nodiscard]] inline controllers::TimeNs monotonicNs() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<controllers::TimeNs>(ts.tv_sec) * controllers::kNsPerSecond + ts.tv_nsec;
}

/// Sleeps for `dt` [ns] (nothing for dt <= 0).
inline void sleepNs(controllers::TimeNs dt) noexcept {
  if (dt <= 0) return;
  const timespec ts{static_cast<time_t>(dt / controllers::kNsPerSecond),
                    static_cast<long>(dt % controllers::kNsPerSecond)};
  nanosleep(&ts, nullptr);
}

/// Sleeps until the absolute CLOCK_MONOTONIC time `t` [ns], through signal interruptions.
inline void sleepUntilNs(controllers::TimeNs t) noexcept {
  const timespec ts{static_cast<time_t>(t / controllers::kNsPerSecond),
                    static_cast<long>(t % controllers::kNsPerSecond)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {}
}

}  // namespace hil::drivers
