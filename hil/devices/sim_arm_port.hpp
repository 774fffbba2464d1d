// SimArmPort: a simulated Panda (sim::SimArm, stepped by the bench's world loop) offered to a
// self-clocked client on another thread, the way FCI offers a robot to libfranka: the newest
// state after each physics step, the newest torque command applied before the next one.
//
// It is what stands between the world and whatever plays the robot's network side: the
// libfranka stand-in of the tests (tests/support/franka_shim, paced mode) and, later, the FCI
// protocol server. The world loop pumps it (pumpCommands before a step, pump after it, as
// hil/devices/emulation.hpp pumps every emulator); the client thread calls the client side.
// Nothing blocks the world loop: states and commands cross in triple buffers (the newest wins,
// as with FCI's UDP packets), requests in atomics. A tick without a new command is a lost
// packet: the SimArm reuses the last torque and counts it (20 in a row abort the motion).
//
// Blocking requests (collision thresholds, error recovery) are what libfranka sends over TCP;
// the client waits for the world loop to apply them, with a timeout.
#pragma once

#include <atomic>
#include <cstdint>

#include "controllers/device_types.hpp"
#include "drivers/monotonic_clock.hpp"
#include "drivers/sim/sim_arm.hpp"
#include "hil/runtime/triple_buffer.hpp"

namespace hil::devices {

using controllers::TimeNs;

class SimArmPort {
 public:
  /// `arm` is configured and activated by its owner (the bench) and must outlive the port.
  explicit SimArmPort(sim::SimArm& arm) : arm_(arm) {}
  SimArmPort(const SimArmPort&) = delete;
  SimArmPort& operator=(const SimArmPort&) = delete;

  // ---- the world loop ------------------------------------------------------------------------
  /// Real-time. Before a physics step at world time `t` [ns]: the newest command, if a new one
  /// came; the client's requests.
  void pumpCommands(TimeNs t) noexcept {
    if (commands_.fetch()) (void)arm_.write(t, commands_.front());
    applyRequests();
  }
  /// Real-time. After a physics step (and during set-up): the state at `t` goes out.
  void pump(TimeNs t) noexcept {
    applyRequests();
    if (silent_.load(std::memory_order_relaxed)) return;
    controllers::ArmState& s = states_.back();
    (void)arm_.read(t, s);
    states_.publish();
    ticks_.fetch_add(1, std::memory_order_release);
  }
  /// The robot stops sending (a cable pulled): no new states until unsilenced. Any thread.
  void setSilent(bool silent) noexcept { silent_.store(silent, std::memory_order_relaxed); }

  // ---- the client thread ---------------------------------------------------------------------
  /// States published so far (a new one means a new 1 ms packet).
  [[nodiscard]] std::uint64_t ticks() const noexcept {
    return ticks_.load(std::memory_order_acquire);
  }
  /// The newest state; false before the first. Real-time.
  bool latestState(controllers::ArmState& out) noexcept {
    if (ticks() == 0) return false;  // acquire: the first publish happened before
    (void)states_.fetch();
    out = states_.front();
    return true;
  }
  /// The torque command for the next step. Real-time.
  void submit(const controllers::ArmCommand& command) noexcept { commands_.write(command); }
  /// FCI's Automatic Error Recovery command: sent, then the world loop passes it to the arm.
  void requestRecovery() noexcept { recovery_.store(true, std::memory_order_release); }
  /// FCI's Set Collision Behavior: waits until the world loop has applied it (at most
  /// `timeout_ns`); false on a timeout or a refusal. Not real-time.
  bool setCollisionBehavior(const controllers::CollisionThresholds& t, TimeNs timeout_ns) {
    thresholds_ = t;
    thresholds_state_.store(kRequested, std::memory_order_release);
    const TimeNs until = drivers::monotonicNs() + timeout_ns;
    while (thresholds_state_.load(std::memory_order_acquire) == kRequested) {
      if (drivers::monotonicNs() > until) return false;
      drivers::sleepNs(200'000);
    }
    return thresholds_state_.exchange(kIdle, std::memory_order_acq_rel) == kApplied;
  }

 private:
  static constexpr int kIdle = 0, kRequested = 1, kApplied = 2, kRefused = 3;

  void applyRequests() noexcept {
    if (recovery_.exchange(false, std::memory_order_acq_rel)) {
      (void)arm_.requestAutomaticErrorRecovery();
    }
    if (thresholds_state_.load(std::memory_order_acquire) == kRequested) {
      bool ok = true;
      try {
        arm_.setCollisionBehavior(thresholds_);
      } catch (...) {
        ok = false;  // an invalid set: FCI's command is rejected
      }
      thresholds_state_.store(ok ? kApplied : kRefused, std::memory_order_release);
    }
  }

  sim::SimArm& arm_;
  runtime::TripleBuffer<controllers::ArmState> states_;
  runtime::TripleBuffer<controllers::ArmCommand> commands_;
  std::atomic<std::uint64_t> ticks_{0};
  std::atomic<bool> silent_{false};
  std::atomic<bool> recovery_{false};
  std::atomic<int> thresholds_state_{kIdle};
  controllers::CollisionThresholds thresholds_;  // written before kRequested, read after it
};

}  // namespace hil::devices
