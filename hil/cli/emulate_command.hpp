// `hil emulate URI...` or `hil emulate --world FILE --station avatar`: standalone device emulators (hil/devices/standalone.hpp) in this
// process until SIGINT or SIGTERM. Prints one line per device on `out` once every device
// serves ("hexe: 127.0.0.1:40123", "svh: /dev/pts/3", "smp+unix: /tmp/sih.sock"), flushed, then
// steps the world at 1 kHz against absolute deadlines on CLOCK_MONOTONIC: a wake-up that is
// late shortens the next wait, a stall of more than 100 ms is skipped (counted), not replayed.
// On the signal it closes everything (sockets, the pty, the socket files it made) and prints
// the loop's figures (steps, wake-up lateness p99 and max, skipped steps) and each device's on
// `err`. Exit codes: 0 stopped by a signal; 2 bad input (a URI, naming the part that is wrong;
// an address off loopback; a file) or a device that cannot be served (a port taken), nothing
// served. With a station (devices::serveStation) it serves that station's hardware from the
// station's part of the world, prints each device's line and then one line starting with
// "stations: ", the YAML flow mapping a scenario pastes as its `stations:`.
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

#include "hil/devices/standalone.hpp"

namespace hil::cli {

struct EmulateOptions {
  std::vector<std::string> uris;
  devices::StandaloneOptions host;  ///< host.station: serve that station's hardware instead
  /// With a station: the SMP hand's Unix socket; empty: one in the temporary directory named
  /// after the station and this process.
  std::string smp_socket_path;
  /// --rt: the loop thread SCHED_FIFO at `rt_priority` and the memory locked (as `hil run
  /// --rt` does for its world loop: one below its arm loops' default 80); without permission a
  /// warning and the loop as it is.
  bool rt{false};
  int rt_priority{79};
};

[[nodiscard]] int emulateCommand(const EmulateOptions& options, std::ostream& out,
                                 std::ostream& err);

}  // namespace hil::cli
