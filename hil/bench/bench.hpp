// `hil bench DEVICE-URI`: one bench routine per device kind, run against a real device or, with
// `--emulator`, against its wire-level emulator started in-process (loopback UDP for RDT, a pty
// for the SVH, a socket pair for SMP/CAN), so the driver code that runs is the same and so is
// the report.
//
//   F/T (benchFt): activate (start streaming), read every 200 us for `duration_s`,
//     keep each new record (by sequence number); report samples, rate [Hz], inter-arrival mean,
//     jitter (standard deviation) and max [ms], the driver's counters (gaps, lost, stale,
//     malformed, status errors), and per axis the mean (the bias: nothing is subtracted) and the
//     standard deviation (the noise) [N, Nm].
//   hand (benchSvh, benchSmp): configure (which homes / references), activate, then channel by
//     channel move to 50 %, 99 % and 0 % of the range (99: the SVH's URDF limits exceed its soft
//     range by up to 0.5 %) while the others hold, in 1 ms cycles;
//     a move is reached when the channel stays within `hand_tolerance_rad` for 20 cycles, within
//     `hand_move_timeout_s`. Report per channel: range, current limit, moves reached, worst
//     settle time [s], worst final error [rad], peak and mean |current| while moving [A].
//   arm (benchArm): the arm routine of arm_bench.hpp (read-only stream: stamp rate and jitter,
//     joint limit margins, tau_ext bias and noise, robot mode, the collision thresholds; with
//     `arm_move`, a +-0.05 rad swing of joint 7 under joint impedance with tracking error and
//     peak torque). Over the FCI driver where hil was built with libfranka 0.9; without it, a
//     message and exit 2 (nothing is touched).
//     `--emulator` runs the same routine on a simulated Panda (SimArm, Bullet, bench-clocked and
//     paced to the wall clock at 1 kHz) standing in for the robot at HOST. That is not an
//     emulation of FCI's wire protocol (which needs libfranka, not available here): the
//     emulator for the arm is the simulated arm behind the same drivers::Arm interface.
//   glove (benchGlove): the glove routine of glove_bench.hpp (stream: sample rate, jitter,
//     per-finger angle ranges; brakes only with `glove_brakes`). Over the SenseGlove driver
//     where hil was built with SGCore; without it, a message and exit 2. No `--emulator`:
//     SGCore's wire is closed (the tests run the routine over the driver compiled against the
//     SGCore stand-in).
//
// With `emulator`, the URI's address is replaced by the emulator's (hexe/netft: 127.0.0.1 and
// the emulator's ephemeral port, query kept; svh: the pty's slave path; smp+can, smp+unix: the
// socket pair, interface name or path kept as a label, module id kept). The F/T emulator streams the constant
// wrench `emulator_wrench` plus Gaussian noise (`emulator_force_noise`, `emulator_torque_noise`,
// seed `emulator_seed`), so its report can be checked against those numbers.
//
// Output: plain lines "key value..." (stable, for scripts). Exit codes: 0 every check passed,
// 1 a check failed (no data, a disconnect during the run, a move not reached), 2 bad input (URI,
// options) or a device that cannot be configured (message on `err`).
#pragma once

#include <array>
#include <cstdint>
#include <iosfwd>
#include <string>

namespace hil::bench {

struct BenchOptions {
  double duration_s{5.0};  ///< F/T, arm: streaming time [s]
  bool emulator{false};    ///< start the matching emulator in-process
  /// F/T emulator: true S_F [N, N, N, Nm, Nm, Nm] and noise per axis [N], [Nm].
  std::array<double, 6> emulator_wrench{1.5, -2.0, 10.0, 0.1, -0.05, 0.2};
  double emulator_force_noise{0.05};
  double emulator_torque_noise{0.002};
  std::uint64_t emulator_seed{1};
  double hand_move_timeout_s{3.0};  ///< per move [s]
  double hand_tolerance_rad{1e-3};  ///< a move is reached within this [rad]
  bool arm_move{false};             ///< arm: the gentle move after the read-only stream
  /// Arm emulator: the single-Panda fixture it simulates (relative to the working directory).
  std::string emulator_arm_urdf{"fixtures/urdf/panda_ft_hand.urdf"};
  /// Arm emulator: a force on the end effector [N, in the arm's base frame] from
  /// `emulator_push_at_s` into the move on, to show that the move stops on a reflex.
  std::array<double, 3> emulator_push_N{0.0, 0.0, 0.0};
  double emulator_push_at_s{1.0};
  bool glove_brakes{false};  ///< glove: engage each finger's brake in turn after the stream
};

// The routines, one per device family; each returns the exit code. `hil bench` finds the one
// for a URI in the device registry (hil/devices/registry.hpp).

/// F/T sensors over RDT (hexe://, netft://).
int benchFt(const std::string& uri, const BenchOptions& o, std::ostream& out, std::ostream& err);
/// The SVH over serial (svh://).
int benchSvh(const std::string& uri, const BenchOptions& o, std::ostream& out, std::ostream& err);
/// Hands of SMP modules over SocketCAN (smp+can://) or a Unix socket (smp+unix://).
int benchSmp(const std::string& uri, const BenchOptions& o, std::ostream& out, std::ostream& err);
/// FCI arms (fci://): arm_bench.hpp's routine.
int benchArm(const std::string& uri, const BenchOptions& o, std::ostream& out, std::ostream& err);
/// SenseGloves (senseglove://): glove_bench.hpp's routine over the SenseGlove driver where hil
/// was built with SGCore; without it, a message saying what to build and exit 2.
int benchGlove(const std::string& uri, const BenchOptions& o, std::ostream& out, std::ostream& err);

}  // namespace hil::bench
