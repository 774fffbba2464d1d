// The FCI arm's device URI, parsed without libfranka (so `hil check` and validation work on a
// machine that has no libfranka, and the tests run everywhere):
//
//   fci://HOST[/][?key=value&...]
//
// HOST is the robot's address as franka::Robot takes it: a name (letters, digits, '.', '-') or
// a dotted IPv4 address. FCI listens on fixed ports (TCP 1337 for commands, UDP for the 1 kHz
// stream), so a port in the URI is an error rather than something silently ignored. Keys (each
// at most once):
//   realtime=enforce|ignore   franka::RealtimeConfig (default enforce, libfranka's default:
//                             control() throws RealtimeException without SCHED_FIFO)
//   limit_rate=on|off         libfranka's torque-rate limiter inside control() (default off:
//                             the stations apply the same 1000 Nm/s limit before write(), and
//                             the conformance suite expects a discontinuity to reach the arm)
//   cutoff_hz=HZ              libfranka's low-pass on the commanded torque, 10..1000 Hz
//                             (default 1000 = franka::kMaxCutoffFrequency, i.e. off)
#pragma once

#include <string>
#include <string_view>

namespace hil::drivers::fci {

inline constexpr double kCutoffOffHz = 1000.0;  ///< franka::kMaxCutoffFrequency: no filtering

struct FciEndpoint {
  std::string host;                ///< franka::Robot's franka_address
  bool realtime_enforce{true};     ///< RealtimeConfig::kEnforce (true) or kIgnore
  bool limit_rate{false};          ///< control()'s limit_rate argument
  double cutoff_hz{kCutoffOffHz};  ///< control()'s cutoff_frequency argument [Hz]
};

struct FciUriParse {
  bool ok{false};
  std::string error;  ///< why parsing failed (empty when ok)
  FciEndpoint endpoint;
};

/// Parses an FCI URI. Never throws except std::bad_alloc; every rejection says why.
[[nodiscard]] FciUriParse parseFciUri(std::string_view uri);

}  // namespace hil::drivers::fci
