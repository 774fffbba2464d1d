// `hil station operator|avatar STATION_FILE (--listen ADDR:PORT | --peer ADDR:PORT) --key FILE
// [--record DIR] [--json FILE] [--duration S]`: one station of the paper's two-PC deployment,
// in real time, its link to the other station over authenticated UDP (hil/link/udp_endpoint.hpp),
// until SIGINT/SIGTERM or the duration; then its summary (the scenario table and the link's
// counters per direction, round trip and clock offset per side).
//
// The station file is a scenario file (SCENARIOS.md's format, the same parser): its world, the
// devices of this station (`stations:`), its controller settings, and for the operator station
// the modelled person's script. The peer station's devices are the peer's file's: any it binds
// to a real device here is refused, and the peer's simulated arm is built only for what this
// station's controllers need of it (the operator's predictive model of the avatar arm and its
// mounting) and never stepped (RunOptions::station). Criteria in a station file should name
// this station's arms and signals only (the peer's are not stepped here).
//
// Exit codes: 0 the station ran (to --duration, or until the signal that stopped it) and every
// criterion passed; 1 a criterion failed or the run broke off for another reason; 2 bad input
// (the role, the addresses, the key file, the station file), nothing run.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <optional>
#include <string>

#include "hil/scenario/scenario.hpp"

namespace hil::cli {

struct StationCommandOptions {
  std::string role;    ///< "operator" or "avatar"
  std::string file;    ///< the station file
  std::string listen;  ///< ADDR:PORT to bind and answer whoever speaks first, or empty
  std::string peer;    ///< ADDR:PORT to send to (binding an ephemeral port), or empty
  std::string key_file;
  std::string record_dir;  ///< `<dir>/<scenario>-<role>.mcap`, or empty
  std::string json;        ///< the result as `hil run --json` writes it, or empty
  /// [s] run this long; unset: until SIGINT/SIGTERM.
  std::optional<double> duration;
  // Hidden, for `hil run` with `transport: udp` (two_stations.hpp), which starts this station:
  std::optional<std::uint64_t> seed;     ///< replaces the file's seed (`--seed`)
  std::optional<std::int64_t> start_at;  ///< CLOCK_MONOTONIC [ns] of t = 0 (`--start-at`)
  std::string result_file;               ///< the result, serializeResult's bytes (`--result`)
};

/// `sc` with only the criteria `role`'s process judges (engine::criterionStation: its own and
/// those of both), and only those of them in `expect: {fail}`.
[[nodiscard]] scenario::Scenario stationPart(const scenario::Scenario& sc, scenario::Station role);

[[nodiscard]] int stationCommand(const StationCommandOptions& options, std::ostream& out,
                                 std::ostream& err);

}  // namespace hil::cli
