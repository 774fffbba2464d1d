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
// real URIs (SCENARIOS.md), e.g. `ft: {right: "hexe://127.0.0.1:30151"}`,
// `hands: {left: "smp+can://can0?module=12"}`. Without --emulate the engine opens them: the
// driver talks to the device at that address. With --emulate, each real device of a kind that
// has a simulation-backed wire emulator gets one, in-process, backed by a simulated device of
// the same slot (same world, same seed stream as `sim` would use), and the real driver talks to
// it over the real wire (emulation.hpp has the timing):
//   hexe:// netft://  an RdtEmulator on UDP. Host 127.0.0.1: bound at exactly the URI's port
//                     (the URI is where the emulator listens; a port in use is a SetupError);
//                     any other host (a real sensor's address, a name): bound at a free port on
//                     127.0.0.1, and the driver's URI is rewritten to it, query kept. The
//                     URI's rate and filter configure the simulated sensor (sampling period,
//                     low-pass), so the wire carries one filter, not two; its counts per unit
//                     are the wire's scaling on both ends.
//   smp+can://        an SmpEmulator on a SOCK_SEQPACKET socket pair (this kernel has no
//                     AF_CAN; the interface is then a label), modules URI module..module+4
//                     backed by a simulated SIH, started referenced. SmpHand's wall-clock
//                     command interval is set to 0 (emulation.hpp says why).
//   svh://            refused (SetupError): the SVH driver homes each channel against its hard
//                     stop at configure, which a simulated hand cannot do while the world
//                     stands still; use `sim`.
//   fci://, senseglove://  refused (SetupError), with or without --emulate: without libfranka
//                     / SGCore the message says hil was built without them; with them, a
//                     self-clocked FCI arm cannot follow the lockstep world, and the glove
//                     driver is not wired in yet. A malformed URI is refused for what is wrong.
// Without --emulate, smp+can:// on this kernel is a SetupError that says so and points at
// --emulate; with a CAN interface the same scenario runs on the bus.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "hil/engine/result.hpp"
#include "hil/engine/run_observer.hpp"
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
};

/// Runs one scenario to its end (or until it breaks off). Never throws: a failure to set up
/// or to run becomes a not-completed result with the reason.
[[nodiscard]] ScenarioResult runScenario(const scenario::Scenario& scenario,
                                         const RunOptions& options = {});

/// Builds the bench without stepping it and without opening a real device or starting an
/// emulator; `options.emulate` says which URIs will be emulated. @throws SetupError naming the
/// file and position.
void checkRunnable(const scenario::Scenario& scenario, const RunOptions& options = {});

}  // namespace hil::engine
