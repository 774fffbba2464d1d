// The stations block: which device each side of each station has (simulated, none, or a real
// driver named by URI), and the references other sections make to those arms and devices.
#include <algorithm>
#include <cstddef>
#include <string>
#include <vector>

#include "hil/calibration/calibration_file.hpp"
#include "hil/devices/registry.hpp"
#include "hil/scenario/parser_sections.hpp"

namespace hil::scenario::parsing {

namespace {

// --- URI schemes -----------------------------------------------------------------------------
//
// The parser names no scheme: the device registry (hil/devices/registry.hpp) says which
// drivers each device kind has.

/// The URI schemes of the real drivers of one device kind, in registry order; the first is the
/// example messages give.
std::vector<std::string_view> driverSchemes(DeviceKind kind) { return devices::schemesOf(kind); }

// --- device bindings -------------------------------------------------------------------------

struct DeviceKey {
  std::string_view key;  ///< stations block key (plural)
  DeviceKind kind;
};

const std::vector<DeviceKey>& deviceKeys(Station station) {
  static const std::vector<DeviceKey> kOperatorKeys{
      {"arms", DeviceKind::kArm}, {"ft", DeviceKind::kFt}, {"gloves", DeviceKind::kGlove}};
  static const std::vector<DeviceKey> kAvatarKeys{
      {"arms", DeviceKind::kArm}, {"ft", DeviceKind::kFt}, {"hands", DeviceKind::kHand}};
  return station == Station::kOperator ? kOperatorKeys : kAvatarKeys;
}

std::vector<std::string_view> keysOf(const std::vector<DeviceKey>& keys) {
  std::vector<std::string_view> out;
  for (const auto& k : keys) out.push_back(k.key);
  return out;
}

std::optional<DeviceBinding> readBinding(ParseState& state, const YAML::Node& node,
                                         const std::string& what, const DeviceKey& key,
                                         bool per_side) {
  if (!node.IsScalar()) {
    state.ctx.error(node, what + " must be sim, none or a device URI" +
                              std::string(per_side ? "" : ", or {left: ..., right: ...}") +
                              ", got " + describeKind(node));
    return std::nullopt;
  }
  const std::string& value = node.Scalar();
  const SourceLocation where = locationOf(node.Mark());
  if (value == "sim") return DeviceBinding{DeviceBinding::Kind::kSim, {}, where};
  if (value == "none") return DeviceBinding{DeviceBinding::Kind::kNone, {}, where};
  const std::vector<std::string_view> schemes = driverSchemes(key.kind);
  const auto sep = value.find("://");
  if (sep == std::string::npos || sep == 0 || sep + 3 == value.size()) {
    state.ctx.error(node, what + ": '" + value + "' is neither sim, none nor a device URI " +
                              "(scheme://address, e.g. " + std::string(schemes.front()) +
                              "://...)");
    return std::nullopt;
  }
  const std::string_view scheme = std::string_view(value).substr(0, sep);
  const devices::DeviceEntry* entry = devices::findDevice(scheme);
  if (entry == nullptr || entry->kind != key.kind) {
    state.ctx.error(node, what + ": no driver for URI scheme '" + std::string(scheme) + "'" +
                              suggestion(scheme, schemes) + " (" + std::string(key.key) +
                              " take: " + joined(schemes) + ")");
    return std::nullopt;
  }
  if (!per_side) {
    state.ctx.error(node, what +
                              ": a device URI names one device; give it per side, e.g. "
                              "{right: \"" +
                              value + "\", left: sim}");
    return std::nullopt;
  }
  return DeviceBinding{DeviceBinding::Kind::kReal, value, where};
}

/// Whether `calibration:` names a file for this side (read or not).
bool hasCalibrationKey(const YAML::Node& node, Station station, Side side) {
  if (!node.IsMap()) return false;
  const YAML::Node sides = node[toString(station)];
  return sides && sides.IsMap() && sides[toString(side)];
}

/// A YAML position back from a SourceLocation, for errors about a binding read earlier.
YAML::Mark markOf(const SourceLocation& at) {
  YAML::Mark mark = YAML::Mark::null_mark();
  if (at.line > 0) {
    mark.pos = 0;
    mark.line = at.line - 1;
    mark.column = at.column - 1;
  }
  return mark;
}

/// One calibration file, read and checked (calibration_file.hpp); nullopt after an error.
std::optional<FtCalibrationFile> readCalibration(ParseState& state, const YAML::Node& node,
                                                 const std::string& what) {
  const auto path = readFixture(state, node, what);
  if (!path) return std::nullopt;
  FtCalibrationFile out;
  out.file = *path;
  out.where = locationOf(node.Mark());
  if (!state.ctx.options().check_fixtures) return out;
  try {
    const calibration::CalibrationFile file = calibration::readCalibrationFile(path->string());
    const controllers::FtCalibration& c = file.result.calibration;
    out.force_bias = {c.force_bias.x(), c.force_bias.y(), c.force_bias.z()};
    out.torque_bias = {c.torque_bias.x(), c.torque_bias.y(), c.torque_bias.z()};
    out.mass = c.mass;
    out.com = {c.com_S.x(), c.com_S.y(), c.com_S.z()};
    out.simulated = file.simulated;
    return out;
  } catch (const calibration::CalibrationFileError& e) {
    state.ctx.error(node,
                    what + ": not a calibration file hil calibrate-ft would write: " + e.what());
  } catch (const std::exception& e) {
    // yaml-cpp's conversions (a key that is not text) throw its own exceptions.
    state.ctx.error(
        node, what + ": cannot read the calibration file " + path->string() + ": " + e.what());
  }
  return std::nullopt;
}

}  // namespace

void parseStations(ParseState& state, const YAML::Node& node) {
  MapReader stations(state.ctx, node, "stations");
  if (!stations.valid()) return;
  stations.allowOnly({"operator", "avatar"});
  for (const Station station : kStations) {
    const auto station_node = stations.get(toString(station));
    StationDevices& devices = station == Station::kOperator
                                  ? state.scenario.stations.operator_station
                                  : state.scenario.stations.avatar;
    if (!station_node) continue;
    MapReader map(state.ctx, *station_node, std::string("stations: ") + toString(station));
    if (!map.valid()) continue;
    map.allowOnly(keysOf(deviceKeys(station)));
    for (const DeviceKey& key : deviceKeys(station)) {
      const auto value = map.get(key.key);
      if (!value) continue;
      SideBindings& bindings = key.kind == DeviceKind::kArm     ? devices.arms
                               : key.kind == DeviceKind::kFt    ? devices.ft
                               : key.kind == DeviceKind::kGlove ? devices.gloves
                                                                : devices.hands;
      const std::string what = map.what() + ": " + std::string(key.key);
      if (value->IsMap()) {
        MapReader sides(state.ctx, *value, what);
        sides.allowOnly({"left", "right"});
        for (const Side side : kSides) {
          if (const auto side_node = sides.get(toString(side))) {
            if (auto b = readBinding(state, *side_node, what + ": " + toString(side), key, true)) {
              bindings[static_cast<std::size_t>(side)] = *b;
            }
          }
        }
      } else if (auto b = readBinding(state, *value, what, key, false)) {
        bindings = {*b, *b};
      }
    }
    // The sensor and the hand sit on the arm's flange: without the arm there is nothing to
    // carry them, and on a real arm they are real (the world can simulate neither on it).
    for (const Side side : kSides) {
      const auto s = static_cast<std::size_t>(side);
      if (!devices.arms[s].present() && devices.ft[s].present()) {
        state.ctx.error(*station_node, map.what() + ": the " + toString(side) +
                                           " ft sensor needs the " + toString(side) +
                                           " arm it is mounted on (arms is none there)");
      }
      if (devices.arms[s].kind != DeviceBinding::Kind::kReal) continue;
      const std::pair<const char*, const DeviceBinding*> mounted[] = {{"ft", &devices.ft[s]},
                                                                      {"hands", &devices.hands[s]}};
      for (const auto& [key, b] : mounted) {
        if (!b->simulated()) continue;
        state.ctx.error(b->where.line > 0 ? markOf(b->where) : station_node->Mark(),
                        map.what() + ": " + key + ": " + toString(side) + " is sim, but it is " +
                            "mounted on a real arm (" + devices.arms[s].uri +
                            "): must be real (give its URI, or none)");
      }
    }
  }
}

void parseCalibration(ParseState& state, const YAML::Node* node) {
  Stations& stations = state.scenario.stations;
  if (node) {
    MapReader top(state.ctx, *node, "calibration");
    if (top.valid()) {
      top.allowOnly({"operator", "avatar"});
      for (const Station station : kStations) {
        const auto station_node = top.get(toString(station));
        if (!station_node) continue;
        MapReader sides(state.ctx, *station_node, std::string("calibration: ") + toString(station));
        if (!sides.valid()) continue;
        sides.allowOnly({"left", "right"});
        for (const Side side : kSides) {
          const auto file_node = sides.get(toString(side));
          if (!file_node) continue;
          const std::string what = sides.what() + ": " + toString(side);
          if (!stations.binding(station, side, DeviceKind::kFt).present() ||
              !stations.binding(station, side, DeviceKind::kArm).present()) {
            state.ctx.error(*file_node, what + ": the " + std::string(toString(station)) + " " +
                                            toString(side) +
                                            " side has no F/T sensor to calibrate (ft is none "
                                            "there, or its arm is)");
            continue;
          }
          auto& slot = (station == Station::kOperator ? stations.operator_station : stations.avatar)
                           .ft_calibration[static_cast<std::size_t>(side)];
          slot = readCalibration(state, *file_node, what);
        }
      }
    }
  }
  // A real sensor reads its bias and the weight of its hand: without the calibration its
  // wrench is not the contact's. (A file that failed to read has its own error already.)
  for (const Station station : kStations) {
    const StationDevices& devices = stations.of(station);
    for (const Side side : kSides) {
      const DeviceBinding& ft = devices.ft[static_cast<std::size_t>(side)];
      if (ft.kind != DeviceBinding::Kind::kReal) continue;
      if (devices.ft_calibration[static_cast<std::size_t>(side)]) continue;
      if (node && hasCalibrationKey(*node, station, side)) continue;
      const std::string st = toString(station);
      const std::string sd = toString(side);
      state.ctx.error(markOf(ft.where),
                      "stations: " + st + ": ft: " + sd + ": '" + ft.uri +
                          "' is a real F/T sensor without a calibration: run `hil calibrate-ft "
                          "--arm <its arm's URI> --ft " +
                          ft.uri + " --out FILE` and name the file in `calibration: {" + st +
                          ": {" + sd + ": FILE}}`");
    }
  }
}

std::optional<Station> stationOf(std::string_view s) {
  if (s == "operator") return Station::kOperator;
  if (s == "avatar") return Station::kAvatar;
  return std::nullopt;
}
std::optional<Side> sideOf(std::string_view s) {
  if (s == "left") return Side::kLeft;
  if (s == "right") return Side::kRight;
  return std::nullopt;
}

std::optional<ArmRef> readArm(ParseState& state, const YAML::Node& node, const std::string& what,
                              bool allow_all, std::optional<Station> only) {
  const auto text = readString(state.ctx, node, what);
  if (!text) return std::nullopt;
  if (*text == "all") {
    if (allow_all) return ArmRef{true, Station::kAvatar, Side::kRight};
    state.ctx.error(node, what + ": 'all' is not allowed here; name one arm (e.g. avatar/right)");
    return std::nullopt;
  }
  const auto slash = text->find('/');
  const auto station =
      slash == std::string::npos ? std::nullopt : stationOf(text->substr(0, slash));
  const auto side = slash == std::string::npos ? std::nullopt : sideOf(text->substr(slash + 1));
  if (!station || !side) {
    state.ctx.error(node, what + ": '" + *text + "' is not an arm; write <station>/<side>, e.g. " +
                              "avatar/right or operator/left" + (allow_all ? ", or all" : ""));
    return std::nullopt;
  }
  if (only && *station != *only) {
    state.ctx.error(node, what + ": must be an " + toString(*only) + " arm (" + toString(*only) +
                              "/left or " + toString(*only) + "/right), got '" + *text + "'");
    return std::nullopt;
  }
  if (!state.scenario.stations.binding(*station, *side, DeviceKind::kArm).present()) {
    state.ctx.error(node, what + ": the " + *text + " arm is none in stations");
    return std::nullopt;
  }
  return ArmRef{false, *station, *side};
}

std::optional<DeviceRef> readDevice(ParseState& state, const YAML::Node& node,
                                    const std::string& what,
                                    const std::vector<std::string_view>& kinds) {
  const auto text = readString(state.ctx, node, what);
  if (!text) return std::nullopt;
  const auto first = text->find('/');
  const auto second = first == std::string::npos ? std::string::npos : text->find('/', first + 1);
  const bool three_parts =
      second != std::string::npos && text->find('/', second + 1) == std::string::npos;
  std::optional<Station> station;
  std::optional<Side> side;
  std::string device;
  if (three_parts) {
    station = stationOf(text->substr(0, first));
    side = sideOf(text->substr(first + 1, second - first - 1));
    device = text->substr(second + 1);
  }
  if (!station || !side) {
    state.ctx.error(node, what + ": '" + *text + "' is not a device; write " +
                              "<station>/<side>/<device>, e.g. avatar/right/" +
                              std::string(kinds.front()));
    return std::nullopt;
  }
  if (std::find(kinds.begin(), kinds.end(), device) == kinds.end()) {
    state.ctx.error(node,
                    what + ": device '" + device + "' does not fit here (" + joined(kinds) + ")");
    return std::nullopt;
  }
  DeviceKind kind = DeviceKind::kArm;
  if (device == "ft") kind = DeviceKind::kFt;
  if (device == "glove") kind = DeviceKind::kGlove;
  if (device == "hand") kind = DeviceKind::kHand;
  if ((kind == DeviceKind::kGlove && *station != Station::kOperator) ||
      (kind == DeviceKind::kHand && *station != Station::kAvatar)) {
    state.ctx.error(node, what + ": the " + toString(*station) + " has no " + device +
                              " (gloves are on the operator, hands on the avatar)");
    return std::nullopt;
  }
  if (!state.scenario.stations.binding(*station, *side, kind).present()) {
    state.ctx.error(node, what + ": " + *text + " is none in stations");
    return std::nullopt;
  }
  return DeviceRef{*station, *side, kind};
}

}  // namespace hil::scenario::parsing
