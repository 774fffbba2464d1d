// The scenario engine: builds the bench a scenario describes (world, devices simulated or real,
// both stations, the link, the modelled human), runs it in lockstep at 1 kHz, fires the events,
// evaluates the criteria online and records every signal at its rate.
//
// One cycle at simulated time t (the order is the lockstep contract of drivers/sim/README.md):
//   1. time-triggered events due at t fire; the actions in force apply (pushes, moves, link
//      changes, faults, stops, stalls)
//   2. the modelled human pulls each simulated operator handle toward its target
//   3. each operator side: newest avatar message -> station step -> message up the link
//   4. each avatar side: newest operator message -> station step -> message down the link
//   5. the signals are updated; condition triggers see them (rising edge, then `delay`); the
//      criteria observe; signals due at their rate are recorded
//   6. one physics step (1 ms); with --emulate the wire emulators are pumped before it
//      (commands) and after it (the new instant's records and states): emulation.hpp
//
// Bad input (SetupError) is found before anything runs: checkRunnable builds the bench and
// resolves every name without stepping it. It never opens a real device (a real driver is
// constructed and its URI parsed, but not configured; no emulator is started), so `hil run`
// opens each real device once, for the run. What it can check without opening one, it does: an
// unknown scheme, a malformed URI, a driver that is not built, smp+can:// on a kernel without
// CAN sockets or with no such interface (SocketCAN is probed, the bus is not opened).
//
// Real devices and `--emulate` (RunOptions::emulate). A scenario names real devices by their
// real URIs (SCENARIOS.md). The engine builds each through the device registry
// (hil/devices/registry.hpp, which says per scheme what happens): without --emulate the real
// driver on its real wire; with --emulate the real driver against an in-process wire emulator
// backed by a simulated twin of the same slot (same world, same seed stream as `sim` would use;
// hil/devices/emulation.hpp has the timing), or a SetupError saying why a kind has none. A
// malformed URI, a driver that is not built, or a device this kernel cannot reach (SocketCAN) is
// a SetupError found by checkRunnable, before anything runs.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "hil/engine/result.hpp"
#include "hil/engine/run_observer.hpp"
#include "hil/link/udp_crypto.hpp"
#include "hil/runtime/realtime_config.hpp"
#include "hil/scenario/scenario.hpp"

namespace hil::engine {

/// A scenario that parses but cannot run here: `file:line:column: message`.
class SetupError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct RunOptions {
  /// Write `<record_dir>/<scenario name>.mcap` with every signal; empty: no recording.
  std::string record_dir;
  /// With record_dir: how often the scene (links', objects' poses and contacts as Foxglove's
  /// FrameTransforms and SceneUpdate) is recorded [Hz], rounded to a whole number of 1 ms
  /// ticks; 0: no scene (signals only, no URDF attachments). `hil run --scene-rate`.
  double scene_rate_hz{50.0};
  /// 0: as fast as the CPU allows; otherwise pace to the wall clock, `realtime` simulated
  /// seconds per wall second (1 = real time), with absolute deadlines.
  double realtime{0.0};
  /// Replaces the scenario's seed.
  std::optional<std::uint64_t> seed;
  /// Polled every cycle: true breaks the run off (SIGINT/SIGTERM, see batch.hpp's
  /// stopRequested); the recording is closed and the result says why.
  bool (*stop)() noexcept {nullptr};
  /// Called about once per simulated second with the simulated time [s] (not on the loop's
  /// time budget: keep it cheap).
  std::function<void(double)> progress;
  /// Sees the run (report, viewer); may be null. Must outlive runScenario.
  RunObserver* observer{nullptr};
  /// Put a simulation-backed wire emulator behind every real device that has one (see the file
  /// comment); `hil run --emulate`.
  bool emulate{false};

  /// A wire fault of an emulator at a simulated time, for tests of what the stations do when a
  /// real device's wire breaks mid-run (not on the command line). `device` is the slot's
  /// device, e.g. "avatar/right/ft" or "avatar/left/hand"; it must be emulated in this run.
  struct EmulatorFault {
    enum class Kind : std::uint8_t {
      kSilent,  ///< cable pulled: the emulator reads and drops everything, sends nothing
      kStop,    ///< the emulator is gone: its socket closed (SMP: the driver sees EOF)
    };
    std::string device;
    Kind kind{Kind::kSilent};
    double at_s{0.0};  ///< [s] simulated time
  };
  std::vector<EmulatorFault> emulator_faults;

  /// How the stations' bodies are laid out in Bullet worlds. kPerStation (the bench's): a world
  /// per station, each stepped at every tick, operator first (DESIGN; drivers/sim/README.md,
  /// "Stations"). kShared: both stations in one world, as before issue #17; kept so that a
  /// benchmark compares the two in one run (not on the command line).
  enum class WorldLayout : std::uint8_t { kPerStation, kShared };
  WorldLayout world_layout{WorldLayout::kPerStation};

  /// `hil station operator|avatar` (hil/cli/station_command.hpp): run only `role`'s station of
  /// the scenario, on the real-time runtime, its link to the peer station over UDP
  /// (hil/link/udp_endpoint.hpp) instead of the in-process link. The peer station's slots are
  /// built simulated (the operator's controller needs the avatar arm's model and mounting) but
  /// never stepped, nor is the peer's world. The scenario's link parameters and link actions
  /// impair this station's sending direction at the sender, as InProcessLink does in process.
  struct StationRun {
    scenario::Station role{scenario::Station::kAvatar};
    std::string bind{"127.0.0.1:0"};  ///< local address (`--listen`, or an ephemeral port)
    std::string peer;                 ///< `--peer`; empty: answer whoever speaks first
    link::Key key;
    /// CLOCK_MONOTONIC [ns] at which the run's t = 0 is to be (two processes on one machine
    /// started together: `hil run` with `transport: udp`); unset, or already past: as soon as
    /// the loops are up. How much later it really started is the figure station_start_late.
    std::optional<std::int64_t> start_at;
    /// Called once the socket is bound, with its port (before the loops start).
    std::function<void(std::uint16_t)> on_bound;
  };
  std::optional<StationRun> station;

  /// `--rt`: locked memory and SCHED_FIFO (and CPUs) for the real-time runtime's loops. Without
  /// permission the loops run as they are (the command line warns first); with `enforce`,
  /// checkRunnable refuses.
  runtime::RtOptions rt;
};

/// Runs one scenario to its end (or until it breaks off). Never throws: a failure to set up
/// or to run becomes a not-completed result with the reason.
[[nodiscard]] ScenarioResult runScenario(const scenario::Scenario& scenario,
                                         const RunOptions& options = {});

/// The station whose process judges a criterion when the stations run as two processes (`hil
/// station`): the station of the arm it names, the operator for feedback and brakes, the avatar
/// for grasps and objects (its world), a signal's station (`operator/...`, `avatar/...`) or, for
/// a link signal, the receiving station's (`link/up/...` the avatar, `link/down/...` the
/// operator; a lead criterion by its signal). nullopt: either (`arm: all`), judged by both.
[[nodiscard]] std::optional<scenario::Station> criterionStation(const scenario::Criterion& c);

/// Builds the bench without stepping it and without opening a real device or starting an
/// emulator; `options.emulate` says which URIs will be emulated. @throws SetupError naming the
/// file and position.
void checkRunnable(const scenario::Scenario& scenario, const RunOptions& options = {});

/// What checkRunnable says, after the devices' own checks, of a real F/T sensor whose
/// calibration file was measured on a simulated one (`measured_on: simulation`: its bias and
/// load are not the real sensor's, and would be rendered as contact forces), "" if nothing:
/// file:line:column, the file, the sensor and the `hil calibrate-ft` that makes the right one.
[[nodiscard]] std::string simulatedCalibrationProblem(const scenario::Scenario& scenario,
                                                      const RunOptions& options);

}  // namespace hil::engine
