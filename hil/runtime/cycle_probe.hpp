// A test seam around every cycle of the real-time runtime's loop threads: a test installs a
// probe (e.g. one that counts the heap allocations a cycle makes on its thread) and the loops
// call it as each cycle starts and ends. Null in every real run: one relaxed load per cycle.
#pragma once

#include <atomic>

namespace hil::runtime {

enum class LoopKind : int { kWorld = 0, kArm = 1 };

class CycleProbe {
 public:
  virtual ~CycleProbe() = default;
  virtual void begin(LoopKind loop) noexcept = 0;
  virtual void end(LoopKind loop) noexcept = 0;
};

/// The installed probe, or null. Install before a run and remove after it.
inline std::atomic<CycleProbe*> g_cycle_probe{nullptr};

}  // namespace hil::runtime
