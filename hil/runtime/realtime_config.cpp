#include "hil/runtime/realtime_config.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstring>
#include <thread>

namespace hil::runtime {

namespace {

std::string errnoText(const char* what, int error) {
  return std::string(what) + ": " + std::strerror(error);
}

}  // namespace

std::string lockMemory() {
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    return errnoText("mlockall", errno) + " (raise RLIMIT_MEMLOCK, e.g. memlock in limits.conf)";
  }
  return "";
}

std::string makeThreadRealtime(int priority, int cpu) {
  sched_param param{};
  param.sched_priority = priority;
  if (const int e = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param); e != 0) {
    return errnoText("SCHED_FIFO", e) + " (needs CAP_SYS_NICE or an rtprio limit of " +
           std::to_string(priority) + ")";
  }
  if (cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(static_cast<unsigned>(cpu), &set);
    if (const int e = pthread_setaffinity_np(pthread_self(), sizeof set, &set); e != 0) {
      return errnoText(("CPU " + std::to_string(cpu)).c_str(), e);
    }
  }
  return "";
}

std::string probeRealtime(const RtOptions& options) {
  if (options.priority < 1 || options.priority > 99) {
    return "priority " + std::to_string(options.priority) + " is not in 1..99";
  }
  const unsigned n = std::thread::hardware_concurrency();
  for (int cpu : options.cpus) {
    if (cpu < 0 || (n > 0 && static_cast<unsigned>(cpu) >= n)) {
      return "CPU " + std::to_string(cpu) + " does not exist (this machine has " +
             std::to_string(n) + ")";
    }
  }
  std::string why;
  std::thread probe([&] {
    why = makeThreadRealtime(options.priority, options.cpus.empty() ? -1 : options.cpus.front());
  });
  probe.join();
  if (!why.empty()) return why;
  if (mlockall(MCL_CURRENT) != 0) return errnoText("mlockall", errno);
  munlockall();
  return "";
}

}  // namespace hil::runtime
