// What a wire emulator runs when nothing pumps it (its config's `pumped` is false): its own
// thread, and the two wall-clock loops the emulators run on it. Each emulator supplies only its
// own work (receive what came in, step its mechanics, or serve what is due); the waiting, the
// clock and stopping are here. CLOCK_MONOTONIC throughout (drivers/monotonic_clock.hpp).
#pragma once

#include <poll.h>
#include <time.h>

#include <algorithm>
#include <cstdint>
#include <stop_token>
#include <thread>
#include <utility>

#include "drivers/monotonic_clock.hpp"

namespace hil::drivers {

/// An emulator's own thread. Declare it last among the members, so the loop starts after
/// everything it uses exists; stop() it before closing what the loop reads.
class EmulatorThread {
 public:
  EmulatorThread() = default;
  EmulatorThread(const EmulatorThread&) = delete;
  EmulatorThread& operator=(const EmulatorThread&) = delete;
  ~EmulatorThread() { stop(); }

  /// Runs `loop(std::stop_token)` on the thread.
  template <typename Loop>
  void start(Loop&& loop) {
    thread_ = std::jthread(std::forward<Loop>(loop));
  }

  /// Asks the loop to end and waits for it; nothing when it never started or already ended.
  void stop() {
    if (thread_.joinable()) {
      thread_.request_stop();
      thread_.join();
    }
  }

 private:
  std::jthread thread_;
};

/// The step of a mechanics grid [ns], and the most steps one wake-up catches up on (so a
/// stalled emulator does not spin for long).
inline constexpr std::int64_t kEmulatorStepNs = 1'000'000;
inline constexpr std::int64_t kEmulatorMaxCatchUpSteps = 100;

/// Until `stop`: waits on `fd` (ppoll) at most until the next 1 ms step is due; calls
/// `receive()` when `fd` is readable; then `step(n)` with the whole steps elapsed since the last
/// one, n at most kEmulatorMaxCatchUpSteps (steps beyond that are dropped, the grid keeps its
/// phase). A hang-up or error without data (the peer closed its end: nothing more to read)
/// sleeps 1 ms instead of spinning, and the mechanics keep running.
template <typename Receive, typename Step>
void runStepGrid(const std::stop_token& stop, int fd, Receive&& receive, Step&& step) {
  std::int64_t t_step = monotonicNs();  // time of the last step [ns]
  while (!stop.stop_requested()) {
    const std::int64_t wait =
        std::clamp<std::int64_t>(t_step + kEmulatorStepNs - monotonicNs(), 0, kEmulatorStepNs);
    pollfd p{fd, POLLIN, 0};
    const timespec timeout{0, static_cast<long>(wait)};
    const int rc = ::ppoll(&p, 1, &timeout, nullptr);
    if (rc > 0 && (p.revents & POLLIN) != 0) {
      receive();
    } else if (rc > 0) {
      sleepNs(kEmulatorStepNs);
    }
    const std::int64_t steps = (monotonicNs() - t_step) / kEmulatorStepNs;
    if (steps > 0) {
      step(std::min(steps, kEmulatorMaxCatchUpSteps));
      t_step += steps * kEmulatorStepNs;
    }
  }
}

/// Until `stop`: `serve()` does what is due and returns when it wants to run next
/// [ns, CLOCK_MONOTONIC]; the thread sleeps until then.
template <typename Serve>
void runDeadlines(const std::stop_token& stop, Serve&& serve) {
  while (!stop.stop_requested()) sleepUntilNs(serve());
}

}  // namespace hil::drivers
