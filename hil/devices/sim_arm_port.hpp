// SimArmPort: a simulated Panda (sim::SimArm, stepped by the bench's world loop) offered to a
// self-clocked client on another thread, the way FCI offers a robot to libfranka: the newest
// state after each physics step, the newest torque command applied before the next one.
//
// It is what stands between the world and whatever plays the robot's network side: the
// libfranka stand-in of the tests (tests/support/franka_shim, paced mode) and, later, the FCI
// protocol server. The world loop pumps it (pumpCommands before a step, pump after it, as
// hil/devices/emulation.hpp pumps every emulator); the client thread calls the client side.
// States and commands cross in triple buffers (the newest wins, as with FCI's UDP packets),
// requests in atomics. Each command carries the number of the state it answers. A tick without
// the answer to its state is a lost packet: the SimArm reuses the last torque and counts it (20
// in a row abort the motion).
//
// The one wait: a robot's tick comes 1 ms after the last, so a client always has most of a
// millisecond to answer. The world loop is not hard real time: after it was late it runs its
// missed ticks back to back, which would give the client no time at all and lose commands that
// were not late on the client's side (and two steps' torque change in one would then read as a
// torque discontinuity). So while a motion runs, pumpCommands() gives the client up to
// kAnswerWindowNs from the state's publication to answer it, and only waits when the world
// catches up this fast; a client later than that has lost its packet, as on the real wire.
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
    const TimeNs deadline = published_at_ + kAnswerWindowNs;
    for (;;) {
      if (commands_.fetch()) latest_ = commands_.front();
      const bool in_motion = latest_.tick + kMaxCyclesWithoutAnswer >= published_;
      if (latest_.tick >= published_ || !in_motion || drivers::monotonicNs() >= deadline) break;
      drivers::sleepNs(10'000);
    }
    if (latest_.tick > applied_tick_) {
      (void)arm_.write(t, latest_.command);
      applied_tick_ = latest_.tick;
    }
    applyRequests();
  }
  /// Real-time. After a physics step (and during set-up): the state at `t` goes out.
  void pump(TimeNs t) noexcept {
    applyRequests();
    if (silent_.load(std::memory_order_relaxed)) return;
    TaggedState& s = states_.back();
    (void)arm_.read(t, s.state);
    s.tick = ++published_;
    states_.publish();
    published_at_ = drivers::monotonicNs();
    ticks_.store(published_, std::memory_order_release);
  }
  /// The robot stops sending (a cable pulled): no new states until unsilenced. Any thread.
  void setSilent(bool silent) noexcept { silent_.store(silent, std::memory_order_relaxed); }

  // ---- the client thread ---------------------------------------------------------------------
  /// States published so far (a new one means a new 1 ms packet).
  [[nodiscard]] std::uint64_t ticks() const noexcept {
    return ticks_.load(std::memory_order_acquire);
  }
  /// The newest state and its number (from 1); false before the first. Real-time.
  bool latestState(controllers::ArmState& out, std::uint64_t& tick) noexcept {
    if (ticks() == 0) return false;  // acquire: the first publish happened before
    (void)states_.fetch();
    out = states_.front().state;
    tick = states_.front().tick;
    return true;
  }
  /// The torque command answering state number `tick`, for the next step. Real-time.
  void submit(const controllers::ArmCommand& command, std::uint64_t tick) noexcept {
    commands_.write({command, tick});
  }
  /// FCI's Automatic Error Recovery command: sent, then the world loop passes it to the arm.
  void requestRecovery() noexcept { recovery_.store(true, std::memory_order_release); }
  /// FCI's Set Collision Behavior: waits until the world loop has applied it (at most
  /// `timeout_ns`); false on a timeout or a refusal. Not real-time.
  bool setCollisionBehavior(const controllers::CollisionThresholds& t, TimeNs timeout_ns) {
    thresholds_ = t;
    return request(thresholds_state_, timeout_ns);
  }
  /// FCI's Set Load, the same way: the arm's model changes between two steps of the world loop,
  /// never while it reads the arm. Not real-time.
  bool setLoad(const drivers::ArmLoad& load, TimeNs timeout_ns) {
    load_ = load;
    return request(load_state_, timeout_ns);
  }

 private:
  static constexpr int kIdle = 0, kRequested = 1, kApplied = 2, kRefused = 3;

  /// Hands a request (its value written before) to the world loop and waits for its answer.
  static bool request(std::atomic<int>& state, TimeNs timeout_ns) {
    state.store(kRequested, std::memory_order_release);
    const TimeNs until = drivers::monotonicNs() + timeout_ns;
    while (state.load(std::memory_order_acquire) == kRequested) {
      if (drivers::monotonicNs() > until) return false;
      drivers::sleepNs(200'000);
    }
    return state.exchange(kIdle, std::memory_order_acq_rel) == kApplied;
  }
  static constexpr TimeNs kAnswerWindowNs = 500'000;
  static constexpr std::uint64_t kMaxCyclesWithoutAnswer = 20;  // then not in a motion

  struct TaggedState {
    controllers::ArmState state;
    std::uint64_t tick{0};
  };
  struct TaggedCommand {
    controllers::ArmCommand command;
    std::uint64_t tick{0};
  };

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
    if (load_state_.load(std::memory_order_acquire) == kRequested) {
      bool ok = true;
      try {
        arm_.setLoad(load_);
      } catch (...) {
        ok = false;  // an invalid load: FCI's command is rejected
      }
      load_state_.store(ok ? kApplied : kRefused, std::memory_order_release);
    }
  }

  sim::SimArm& arm_;
  runtime::TripleBuffer<TaggedState> states_;
  runtime::TripleBuffer<TaggedCommand> commands_;
  // The world loop's own:
  std::uint64_t published_{0};     // states published
  TimeNs published_at_{0};         // wall clock of the last [ns]
  TaggedCommand latest_;           // the newest command fetched
  std::uint64_t applied_tick_{0};  // the state the last applied command answered
  std::atomic<std::uint64_t> ticks_{0};
  std::atomic<bool> silent_{false};
  std::atomic<bool> recovery_{false};
  std::atomic<int> thresholds_state_{kIdle};
  controllers::CollisionThresholds thresholds_;  // written before kRequested, read after it
  std::atomic<int> load_state_{kIdle};
  drivers::ArmLoad load_;  // likewise
};

}  // namespace hil::devices
