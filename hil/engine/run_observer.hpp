// A window into a running scenario for tools that are not criteria: the HTML report (plots of
// key signals, rendered key frames), a live viewer. The engine calls it from its loop; an
// observer that wants to keep data decimates it (onCycle comes at 1 kHz) and keeps memory
// bounded by design. Not real-time: anything may happen in onStart and onFinish; onCycle and
// onEvent run on the loop in a lockstep run and should be cheap. A real-time run calls them
// off the loops, from the supervisor with its sampled copy of the bus, and hands the observer
// the worlds' poses instead of the worlds (usePoseSamples).
#pragma once

#include <string>

#include "hil/engine/result.hpp"
#include "hil/engine/signal_bus.hpp"
#include "hil/scenario/scenario.hpp"

namespace hil::sim {
class WorldView;
struct PoseSample;
}  // namespace hil::sim

namespace hil::engine {

class RunObserver {
 public:
  virtual ~RunObserver() = default;
  /// Real-time runs only, before onStart. From onStart's return on the worlds step on another
  /// thread and must not be read; `*poses` holds their poses at the instant of each onCycle and
  /// onEvent call (the supervisor's sampled copy, sim::PoseSample, numbered as the WorldView
  /// numbers them), and still at onFinish. Observers that do not draw the world ignore it.
  virtual void usePoseSamples(const sim::PoseSample* poses) { (void)poses; }
  /// The bench is built, nothing has run. `worlds`: both stations' worlds, one scene in the
  /// world frame (sim::WorldView); they live until onFinish returns.
  virtual void onStart(const scenario::Scenario& scenario, const sim::WorldView& worlds,
                       const SignalBus& bus) = 0;
  /// After every cycle's signals are updated, at simulated time t [s].
  virtual void onCycle(double t, const SignalBus& bus) = 0;
  /// An event fired at t [s].
  virtual void onEvent(const std::string& id, double t) = 0;
  /// The run ended (or broke off); `result` holds the verdicts.
  virtual void onFinish(const ScenarioResult& result) = 0;
};

}  // namespace hil::engine
