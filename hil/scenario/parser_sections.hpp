// The sections of a scenario file as the parser reads them (private to hil/scenario). Each
// parse* function handles one block of the format and keeps going after an error, so that a
// file's mistakes are reported together:
//
//   parser.cpp           the top level, link and controllers; fixtures, times and signals
//   parser_stations.cpp  stations (device bindings, the URI schemes), the F/T calibration files,
//                        and references to their arms and devices
//   parser_operator.cpp  the modelled human: hand and finger keyframes, recorded motions
//   parser_events.cpp    events: triggers and every action
//   parser_criteria.cpp  criteria, and expect (the negative controls naming them)
//
// The sections run in file order (stations, calibration, link, controllers, operator, events, criteria), and
// each may rely on what the ones before it left in the ParseState.
#pragma once

#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "hil/scenario/scenario.hpp"
#include "hil/scenario/signals.hpp"
#include "hil/scenario/yaml_reader.hpp"

namespace hil::scenario::parsing {

/// One file's parse: the diagnostics, the scenario being filled, and what later sections check
/// against.
struct ParseState {
  ParseState(Context& context, Scenario& filled) : ctx(context), scenario(filled) {}

  Context& ctx;
  Scenario& scenario;
  bool duration_known{false};       ///< scenario.duration was read: times are checked against it
  std::vector<SignalInfo> signals;  ///< what the stations record (set once they are read)
  /// Every event id read, also of events left out for their errors, so that criteria naming
  /// them do not add a second, misleading error.
  std::set<std::string> known_event_ids;
  /// The same for criteria (`expect: fail` names them).
  std::set<std::string> known_criterion_ids;
};

// --- shared readers (parser.cpp) -------------------------------------------------------------

/// A fixture file, resolved (resolveFixture) unless ParseOptions::check_fixtures is off.
[[nodiscard]] std::optional<std::filesystem::path> readFixture(ParseState& state,
                                                               const YAML::Node& node,
                                                               std::string_view what);

/// A time in [0, duration] (s).
[[nodiscard]] std::optional<double> readTime(ParseState& state, const YAML::Node& node,
                                             std::string_view what);

/// A signal this scenario records; nullptr (and an error) if it is not one.
[[nodiscard]] const SignalInfo* readSignal(ParseState& state, const YAML::Node& node,
                                           const std::string& what);

/// `component`: an index into the signal, or norm, max, min. Required for a vector signal.
[[nodiscard]] std::optional<SignalCondition::Component> readComponent(ParseState& state,
                                                                      const MapReader& map,
                                                                      const SignalInfo& signal);

// --- stations (parser_stations.cpp) ----------------------------------------------------------

void parseStations(ParseState& state, const YAML::Node& node);
/// `calibration:` (may be absent: null), after the stations; also refuses a real F/T sensor
/// that has no calibration file.
void parseCalibration(ParseState& state, const YAML::Node* node);

[[nodiscard]] std::optional<Station> stationOf(std::string_view s);
[[nodiscard]] std::optional<Side> sideOf(std::string_view s);

/// `<station>/<side>` (or `all` when allowed), naming an arm the stations have.
[[nodiscard]] std::optional<ArmRef> readArm(ParseState& state, const YAML::Node& node,
                                            const std::string& what, bool allow_all,
                                            std::optional<Station> only = std::nullopt);

/// `<station>/<side>/<device>`, with the device one of `kinds` and present in the stations.
[[nodiscard]] std::optional<DeviceRef> readDevice(ParseState& state, const YAML::Node& node,
                                                  const std::string& what,
                                                  const std::vector<std::string_view>& kinds);

// --- the other sections ----------------------------------------------------------------------

void parseOperator(ParseState& state, const YAML::Node& node);  // parser_operator.cpp
void parseEvents(ParseState& state, const YAML::Node& node);    // parser_events.cpp
/// `expect:` (after the criteria): `fail: [criterion ids]`, a negative control.
void parseExpect(ParseState& state, const YAML::Node& node);
void parseCriteria(ParseState& state, const YAML::Node& node);  // parser_criteria.cpp

}  // namespace hil::scenario::parsing
