// `hil run` of a scenario with `link: {transport: udp}`: the paper's two-PC deployment on one
// machine. The avatar station runs as a child process (`hil station avatar FILE --listen
// 127.0.0.1:0`, this very binary), the operator station in the calling process (RunOptions::
// station), both in real time, joined by the UDP endpoint on loopback with a fresh pre-shared
// key (a temporary folder of mode 0700 holding a key file of mode 0600, removed afterwards).
// Both take t = 0 at one CLOCK_MONOTONIC instant chosen before the child starts, so their
// events and windows line up. Each station judges its own criteria (engine::criterionStation;
// `arm: all` ones are judged by both and reported as `<id> (operator)` and `<id> (avatar)`); the
// child's result comes back in batch.hpp's binary format and is merged into one result: its
// criteria, its figures prefixed `avatar_`, its recording `<scenario>-avatar.mcap` beside the
// operator's `<scenario>.mcap`.
#pragma once

#include <string>

#include "hil/engine/engine.hpp"
#include "hil/scenario/scenario.hpp"

namespace hil::cli {

/// Runs `sc` as two processes (see above); `hil_exe` is the hil binary to start the avatar
/// station with. Never throws: a child that cannot start, never says where it listens, or
/// dies without a result gives a not-completed result saying so (with its stderr's last lines).
[[nodiscard]] engine::ScenarioResult runTwoStations(const scenario::Scenario& sc,
                                                    const engine::RunOptions& options,
                                                    const std::string& hil_exe);

/// The running binary (/proc/self/exe), for runTwoStations.
[[nodiscard]] std::string selfExecutable();

}  // namespace hil::cli
