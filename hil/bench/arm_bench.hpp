// The arm bench routine (`hil bench fci://HOST`), written once against drivers::Arm so the same
// code runs over the FCI driver (self-clocked: the routine is the CycleSink of libfranka's
// loop) and over the simulated arm (bench-clocked: the caller's tick steps the world).
//
// Read-only by default: the arm is configured but never activated, and nothing is written or
// sent (not even collision thresholds). For `duration_s` of device time it reads every state and
// keeps (no allocation per cycle):
//   - the state's time stamps: rate [Hz], interval mean, jitter (standard deviation), max [ms]
//     and stamps missing on FCI's 1 ms grid; and the same for the states' arrival on the wall
//     clock (what a controller sees; on FCI the stamps have 1 ms resolution, so only the
//     arrival shows sub-millisecond jitter);
//   - each joint against the Panda's documented limits (arm_bench_math.hpp): the smallest
//     margin to the nearer limit seen, flagged `near` within 5 % of the range, `beyond` outside;
//   - tau_ext_hat_filtered, the measured torque minus the robot's model (gravity at rest):
//     per joint mean (bias), standard deviation (noise) and max |.| [Nm];
//   - robot_mode at the start and the end, and current_errors;
//   - the collision thresholds the bench would set, checked (finite, 0 <= lower <= upper) and
//     against tau_ext at rest: a residual above the lower threshold would read as contact.
//
// With `move`, afterwards: the thresholds are sent (setCollisionBehavior), the arm is activated,
// and joint 7 swings +-`move.amplitude_rad` about where it stands (SwingProfile: quintic
// segments, peak speed 15/8 A / T, 0.094 rad/s by default) while joints 1-6 hold, under a joint
// impedance law tau_d = K (q_d - q) + D (dq_d - dq), gravity excluded as FCI expects (the robot
// adds it), rate-limited to FCI's 1000 Nm/s. The move stops at once (motion_finished) if the arm
// reflexes or refuses a command, if any joint passes `move_velocity_guard` (far below the
// documented dq_max), or if a command would exceed `move_torque_cap_fraction` of tau_max. It
// reports the tracking error of joint 7, the reached offsets, the peak speed, the peak commanded
// torque per joint and tau_ext during the move. It never recovers from a reflex on its own.
//
// Output: the line-oriented "key value..." format of the other bench routines, ending with
// `result ok` or `result FAIL`. Returns 0 ok, 1 a check failed, 2 the arm cannot be configured.
#pragma once

#include <array>
#include <functional>
#include <iosfwd>
#include <string>

#include "drivers/arm.hpp"
#include "hil/bench/arm_bench_math.hpp"

namespace hil::bench {

struct ArmBenchOptions {
  double duration_s{5.0};  ///< read-only stream [s of device time]
  bool move{false};        ///< then the gentle move of joint 7
  /// What the bench sets before a move: the defaults are libfranka's examples' values.
  controllers::CollisionThresholds thresholds{};
  SwingProfile swing{};
  /// Joint impedance gains [Nm/rad], [Nm s/rad]. Stiffness: joint 7's inertia then lags by
  /// well under a milliradian at the profile's accelerations, and a few mrad of error ask for
  /// a fraction of a newton-metre. Damping: the law is sampled every 1 ms, and a gain D on a
  /// joint of inertia I is stable only for D dt / I < 2 (non-oscillating below 1). Joint 7 with
  /// the hand has I = 0.0059 kg m^2 at the ready pose (the model's M77; only link inertia: the
  /// simulated arm has no rotor inertia, the real one adds its reflected rotor inertia), so
  /// its D = 3 keeps D dt / I at 0.5 (the libfranka example's 15 would be 2.5: it oscillates
  /// on the simulated links). Joints 1-6 (I 0.08-1.6 kg m^2) stay below 0.4.
  std::array<double, 7> stiffness{600, 600, 600, 600, 250, 150, 50};
  std::array<double, 7> damping{50, 50, 50, 50, 30, 25, 3};
  /// Any |dq| above this stops the move [rad/s]: 1.6 x the plan's peak, far below the
  /// documented dq_max (2.175 / 2.61 rad/s).
  double move_velocity_guard{0.15};
  double move_torque_cap_fraction{0.1};  ///< |tau_d| above this share of tau_max stops it [-]
  double near_limit_fraction{0.05};      ///< a margin below this share of the range is `near`
  double rate_tolerance{0.05};           ///< stamp rate within this share of 1 kHz [-]
  /// Device label for the `device` line (which arm this is, and how it is reached).
  std::string device_description{"Franka Panda over FCI (libfranka 0.9)"};
};

/// Advances a bench-clocked arm by one 1 ms cycle and returns the bench clock [ns] (a world
/// step, paced or not). Unused for a self-clocked arm.
using ArmTick = std::function<TimeNs()>;
/// Called inside every move cycle, before the write, with the time since the move began [s]
/// (the emulator pushes the simulated arm from here). Must be real-time; may be empty.
using ArmMoveHook = std::function<void(double)>;

/// Runs the routine on `arm` (unconfigured; it is shut down at the end). `start` is the bench
/// clock now [ns] (bench-clocked only). Not real-time; its per-cycle part is.
int runArmBench(drivers::Arm& arm, const std::string& uri, const ArmBenchOptions& options,
                TimeNs start, const ArmTick& tick, const ArmMoveHook& move_hook, std::ostream& out,
                std::ostream& err);

}  // namespace hil::bench
