// `hil run --emulate` with an `fci://` arm: the arm's simulated twin (a SimArm of the bench's
// world) behind the FCI protocol-5 server (fci_server.hpp) on a loopback address, in this
// process, pumped by the world loop; the arm's real driver (drivers/fci over libfranka 0.9, or
// in the tests over the wire-backed libfranka stand-in) connects to it over TCP 1337 and the UDP
// stream as to the robot. So a `hil` built with libfranka drives its own FCI driver through
// real libfranka against the simulated Panda, with every FCI behaviour the server models.
//
// The address: the scenario's host if it is an IPv4 loopback address (127.0.0.0/8), else the
// first of 127.1.0.2, 127.1.1.2, ... whose TCP port 1337 is free (libfranka knows no other
// port, so each served arm needs its own address); the driver is given the URI with that host
// (its query kept).
//
// Lifecycle: the twin is configured and activated by the bench (Bench::startDevices), before
// the real driver opens; the server is built when the twin is activated (it needs the arm's
// model) and lives until the twin is destroyed. Time: the server's clock is the world's time
// plus the set-up time: during set-up (the world stands still while the drivers open, the
// EmulatorSet pumping on its own clock) it is stepped once per wall-clock millisecond, so the
// state stream's message_id counts up by one per state as libfranka needs (its receive waits for
// a message_id above the last it took); in the run it is stepped with the world, before the
// physics (commands, requests) and after it (the state, responses). Silent (the tests' emulator
// fault): the server is no longer pumped, so the driver sees no state and FCI's missed-command
// check ends a motion; stop(): the same.
#pragma once

#include <string>

#include "hil/devices/registry.hpp"

namespace hil::devices {

/// The twin and the served robot of an `fci://` slot under --emulate (the file comment), its
/// driver not yet made: `d.twin` and `d.emulator` are set, the emulator added to
/// `c.emulators`; `driver_uri` is the URI the driver must be given. Throws DeviceError naming
/// the slot for a URI that is not fci:// or when no loopback address is free.
[[nodiscard]] DeviceInstance serveFciInProcess(const DeviceContext& c, std::string& driver_uri);

}  // namespace hil::devices
