// Real-time hygiene for the loop threads, as libfranka's RealtimeConfig does it for its own:
// memory locked (no page fault in a cycle), SCHED_FIFO at a priority, optionally a CPU each.
// `hil run --rt` asks for it; without permission (no CAP_SYS_NICE / RLIMIT_RTPRIO, or a
// RLIMIT_MEMLOCK too small) it warns and runs without, and `--rt=enforce` refuses to run.
#pragma once

#include <string>
#include <vector>

namespace hil::runtime {

struct RtOptions {
  bool enabled{false};    ///< --rt
  bool enforce{false};    ///< --rt=enforce: exit 2 when not permitted
  int priority{80};       ///< SCHED_FIFO priority of the arm loops (the world loop: one less)
  std::vector<int> cpus;  ///< CPUs for the loops, in order world, arm 1, arm 2, ... (cycled)
};

/// Locks the process's memory (mlockall current and future). "" if done, else why not.
[[nodiscard]] std::string lockMemory();
/// Makes the calling thread SCHED_FIFO at `priority` and, if cpu >= 0, pins it there. "" if
/// done, else why not (the thread is left as it was).
[[nodiscard]] std::string makeThreadRealtime(int priority, int cpu);
/// Whether this process may do both: tried on a short-lived thread and undone. "" or why not.
[[nodiscard]] std::string probeRealtime(const RtOptions& options);

}  // namespace hil::runtime
