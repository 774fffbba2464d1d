#include "hil/cli/emulate_command.hpp"

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <memory>
#include <ostream>

#include "drivers/monotonic_clock.hpp"
#include "drivers/sim/world.hpp"
#include "hil/devices/registry.hpp"
#include "hil/runtime/pacer.hpp"
#include "hil/runtime/realtime_config.hpp"

namespace hil::cli {

namespace {

using controllers::TimeNs;

volatile std::sig_atomic_t g_signal = 0;

extern "C" void onStopSignal(int signal) { g_signal = signal; }

/// SIGINT and SIGTERM set g_signal while this lives (no SA_RESTART: a sleep returns early);
/// SIGPIPE is ignored (a host that hangs up must not end the process). Restored on exit.
class StopSignals {
 public:
  StopSignals() {
    g_signal = 0;
    struct sigaction sa {};
    sa.sa_handler = onStopSignal;
    sigemptyset(&sa.sa_mask);
    ::sigaction(SIGINT, &sa, &old_int_);
    ::sigaction(SIGTERM, &sa, &old_term_);
    struct sigaction ignore {};
    ignore.sa_handler = SIG_IGN;
    sigemptyset(&ignore.sa_mask);
    ::sigaction(SIGPIPE, &ignore, &old_pipe_);
  }
  ~StopSignals() {
    ::sigaction(SIGINT, &old_int_, nullptr);
    ::sigaction(SIGTERM, &old_term_, nullptr);
    ::sigaction(SIGPIPE, &old_pipe_, nullptr);
  }
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

 private:
  struct sigaction old_int_ {};
  struct sigaction old_term_ {};
  struct sigaction old_pipe_ {};
};

std::string us(TimeNs ns) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f us", static_cast<double>(ns) * 1e-3);
  return buf;
}

}  // namespace

int emulateCommand(const EmulateOptions& options, std::ostream& out, std::ostream& err) {
  const bool station = !options.host.station.empty();
  if (options.uris.empty() && !station) {
    err << "hil emulate: no device URI given\n";
    return 2;
  }
  if (station && (!options.uris.empty() || !options.host.arm_base_link.empty())) {
    err << "hil emulate: --station serves the station's own devices on their own arms: give "
           "no URIs and no --arm with it\n";
    return 2;
  }
  // Signals first, so one that arrives while the devices are built is not lost.
  const StopSignals signals;
  std::unique_ptr<devices::StandaloneEmulators> host;
  std::string stations_line;
  try {
    host = std::make_unique<devices::StandaloneEmulators>(options.host);
    for (const std::string& uri : options.uris) host->serve(uri);
    if (station) {
      std::string smp = options.smp_socket_path;
      if (smp.empty()) {
        smp = (std::filesystem::temp_directory_path() /
               ("hil-" + options.host.station + "-left-" + std::to_string(::getpid()) + ".sock"))
                  .string();
      }
      stations_line = devices::serveStation(*host, smp);
    }
  } catch (const std::exception& e) {
    err << "hil emulate: " << e.what() << '\n';
    return 2;
  }
  for (const auto& d : host->devices()) out << d->endpoint() << '\n';
  if (station) out << stations_line << '\n';
  out.flush();
  err << "hil emulate: serving " << host->devices().size() << " device"
      << (host->devices().size() == 1 ? "" : "s")
      << (station ? " of the " + options.host.station + " station"
                  : std::string(" on a simulated arm"))
      << " at 1 kHz; SIGINT or SIGTERM stops" << std::endl;

  if (options.rt) {
    std::string why = runtime::lockMemory();
    const std::string fifo = runtime::makeThreadRealtime(options.rt_priority, -1);
    if (!fifo.empty()) why += (why.empty() ? "" : "; ") + fifo;
    if (!why.empty()) err << "hil emulate: --rt: " << why << "; running without" << std::endl;
  }
  constexpr TimeNs kPeriod = sim::kStepNs;
  constexpr TimeNs kStall = 100 * kPeriod;  // later than this: skip ahead, do not replay
  runtime::JitterStats lateness;
  std::uint64_t skipped = 0;
  const TimeNs t0 = drivers::monotonicNs();
  TimeNs deadline = t0;
  while (g_signal == 0) {
    host->step();
    deadline += kPeriod;
    drivers::sleepUntilNs(deadline);
    const TimeNs late = drivers::monotonicNs() - deadline;
    if (late > kStall) {
      skipped += static_cast<std::uint64_t>(late / kPeriod);
      deadline += (late / kPeriod) * kPeriod;
    }
    lateness.record(late > 0 ? late : 0, kPeriod);
  }
  const double ran_s = static_cast<double>(drivers::monotonicNs() - t0) * 1e-9;
  const int stopped_by = g_signal;
  char head[160];
  std::snprintf(head, sizeof head, "hil emulate: stopped by %s after %.3f s: %llu steps",
                stopped_by == SIGINT ? "SIGINT" : "SIGTERM", ran_s,
                static_cast<unsigned long long>(lateness.cycles));
  err << head << ", wake-up late p99 < " << us(lateness.percentileUpperBound(0.99)) << ", max "
      << us(lateness.max_late) << ", " << lateness.overruns << " overruns, " << skipped
      << " steps skipped\n";
  for (const auto& d : host->devices()) {
    const std::string s = d->summary();
    err << "hil emulate: " << d->endpoint() << (s.empty() ? "" : ": " + s) << '\n';
  }
  host.reset();  // closes every socket and the pty, removes the socket files it made
  return 0;
}

}  // namespace hil::cli
