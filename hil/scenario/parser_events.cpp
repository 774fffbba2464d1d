// The events block: each event's id, its trigger (a time, or a signal crossing a threshold) and
// its action with the action's own keys.
#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "hil/scenario/parser_sections.hpp"

namespace hil::scenario::parsing {

namespace {

/// A body a force can act on: `<station>/<side>/<link>` or the name of an object.
std::optional<std::string> readBody(ParseState& state, const YAML::Node& node,
                                    const std::string& what) {
  const auto text = readString(state.ctx, node, what);
  if (!text) return std::nullopt;
  if (text->find('/') == std::string::npos) {
    if (isIdentifier(*text)) return text;
  } else {
    const auto first = text->find('/');
    const auto second = text->find('/', first + 1);
    if (second != std::string::npos && text->find('/', second + 1) == std::string::npos &&
        stationOf(text->substr(0, first)) && sideOf(text->substr(first + 1, second - first - 1)) &&
        isIdentifier(text->substr(second + 1))) {
      return text;
    }
  }
  state.ctx.error(node, what + ": '" + *text + "' is not a body; write <station>/<side>/<link> " +
                            "(e.g. avatar/right/palm) or an object's name");
  return std::nullopt;
}

const std::vector<std::string_view>& actionNames() {
  static const std::vector<std::string_view> kNames{"push",
                                                    "spawn",
                                                    "move",
                                                    "link_outage",
                                                    "link",
                                                    "sensor_fault",
                                                    "device_fault",
                                                    "user_stop",
                                                    "user_release",
                                                    "collision_thresholds",
                                                    "controller_stall",
                                                    "mark"};
  return kNames;
}

std::vector<std::string_view> actionKeys(std::string_view action) {
  if (action == "push") return {"body", "force", "torque", "duration"};
  if (action == "spawn") {
    return {"object", "fixture", "shape", "size", "radius", "length", "mass", "hole", "xyz", "rpy"};
  }
  if (action == "move") return {"object", "xyz", "rpy", "duration"};
  if (action == "link_outage") return {"direction", "duration"};
  if (action == "link") return {"direction", "latency", "jitter", "loss", "reorder", "duration"};
  if (action == "sensor_fault") return {"sensor", "kind", "value", "duration"};
  if (action == "device_fault") return {"device", "kind", "duration"};
  if (action == "user_stop" || action == "user_release") return {"arm"};
  if (action == "collision_thresholds") {
    return {"arm", "force", "torque", "force_contact", "torque_contact"};
  }
  if (action == "controller_stall") return {"loop", "duration"};
  if (action == "mark") return {"duration"};
  return {};
}

std::optional<SignalCondition> parseCondition(ParseState& state, const YAML::Node& node,
                                              const std::string& what) {
  MapReader map(state.ctx, node, what);
  if (!map.valid()) return std::nullopt;
  map.allowOnly({"signal", "component", "above", "below"});
  SignalCondition condition;
  const SignalInfo* signal = nullptr;
  if (const auto s = map.required("signal")) {
    signal = readSignal(state, *s, keyWhat(map, "signal"));
    if (signal != nullptr) condition.signal = signal->name;
  }
  std::optional<SignalCondition::Component> component;
  if (signal != nullptr) component = readComponent(state, map, *signal);
  const auto above = map.get("above");
  const auto below = map.get("below");
  std::optional<double> threshold;
  if (above && below) {
    state.ctx.error(*map.keyNode("below"), what + ": give above or below, not both");
  } else if (!above && !below) {
    state.ctx.error(map.node(), what + ": missing the threshold: above: <value> or below: <value>");
  } else {
    condition.comparison =
        above ? SignalCondition::Comparison::kAbove : SignalCondition::Comparison::kBelow;
    threshold =
        readNumber(state.ctx, above ? *above : *below, keyWhat(map, above ? "above" : "below"));
  }
  if (signal == nullptr || !component || !threshold) return std::nullopt;
  condition.component = *component;
  condition.threshold = *threshold;
  return condition;
}

LinkDirection readDirection(ParseState& state, const MapReader& map) {
  const auto node = map.get("direction");
  if (!node) return LinkDirection::kBoth;
  const auto d = readChoice(state.ctx, *node, keyWhat(map, "direction"), {"up", "down", "both"});
  if (d == "up") return LinkDirection::kUp;
  if (d == "down") return LinkDirection::kDown;
  return LinkDirection::kBoth;
}

SpawnAction parseSpawn(ParseState& state, const MapReader& map) {
  SpawnAction a;
  if (const auto n = map.required("object"))
    a.object = readIdentifier(state.ctx, *n, keyWhat(map, "object")).value_or("");
  if (const auto n = map.required("xyz"))
    a.xyz = readArray<3>(state.ctx, *n, keyWhat(map, "xyz")).value_or(Vec3{});
  if (const auto n = map.get("rpy"))
    a.rpy = readArray<3>(state.ctx, *n, keyWhat(map, "rpy")).value_or(Vec3{});
  const auto fixture = map.get("fixture");
  const auto shape = map.get("shape");
  if (fixture && shape) {
    state.ctx.error(*map.keyNode("shape"), map.what() + ": give fixture or shape, not both");
    return a;
  }
  if (fixture) {
    for (const char* key : {"size", "radius", "length", "mass", "hole"}) {
      if (const auto k = map.keyNode(key)) {
        state.ctx.error(*k, map.what() + ": " + key + " describes an inline shape; the fixture " +
                                "file gives the object's geometry");
      }
    }
    if (auto path = readFixture(state, *fixture, keyWhat(map, "fixture"))) a.fixture = *path;
    return a;
  }
  if (!shape) {
    state.ctx.error(map.node(), map.what() +
                                    ": a spawn needs fixture: <file> or shape: "
                                    "box|cylinder|sphere");
    return a;
  }
  const auto kind =
      readChoice(state.ctx, *shape, keyWhat(map, "shape"), {"box", "cylinder", "sphere"});
  if (!kind) return a;
  ObjectShape s;
  const auto reject = [&](const char* key) {
    if (const auto k = map.keyNode(key)) {
      state.ctx.error(*k, map.what() + ": " + key + " does not apply to a " + *kind);
    }
  };
  if (*kind != "box") reject("hole");
  if (*kind == "box") {
    s.kind = ObjectShape::Kind::kBox;
    if (const auto n = map.required("size"))
      s.size = readArray<3>(state.ctx, *n, keyWhat(map, "size"), Range::kPositive).value_or(Vec3{});
    if (const auto n = map.get("hole")) {
      if (auto h = readArray<2>(state.ctx, *n, keyWhat(map, "hole"), Range::kPositive)) {
        if ((*h)[0] >= s.size[0] || (*h)[1] >= s.size[1]) {
          state.ctx.error(*n, keyWhat(map, "hole") + " must be smaller than the box's x and y");
        }
        s.hole = *h;
      }
    }
    reject("radius");
    reject("length");
  } else if (*kind == "cylinder") {
    s.kind = ObjectShape::Kind::kCylinder;
    s.radius = requiredNumber(state.ctx, map, "radius", Range::kPositive, "m").value_or(0.0);
    s.length = requiredNumber(state.ctx, map, "length", Range::kPositive, "m").value_or(0.0);
    reject("size");
  } else {
    s.kind = ObjectShape::Kind::kSphere;
    s.radius = requiredNumber(state.ctx, map, "radius", Range::kPositive, "m").value_or(0.0);
    reject("size");
    reject("length");
  }
  optionalNumber(state.ctx, map, "mass", Range::kNonNegative, a.mass, "kg");
  a.shape = s;
  return a;
}

SensorFaultAction parseSensorFault(ParseState& state, const MapReader& map) {
  SensorFaultAction a;
  std::size_t components = 6;
  if (const auto n = map.required("sensor")) {
    if (auto d = readDevice(state, *n, keyWhat(map, "sensor"), {"ft", "arm"})) {
      a.sensor = *d;
      components = d->kind == DeviceKind::kArm ? 7 : 6;
    }
  }
  std::optional<std::string> kind;
  if (const auto n = map.required("kind")) {
    kind = readChoice(state.ctx, *n, keyWhat(map, "kind"),
                      {"bias", "noise", "dropout", "stuck", "nan"});
  }
  using Kind = SensorFaultAction::Kind;
  if (kind == "bias") a.kind = Kind::kBias;
  if (kind == "noise") a.kind = Kind::kNoise;
  if (kind == "dropout") a.kind = Kind::kDropout;
  if (kind == "stuck") a.kind = Kind::kStuck;
  if (kind == "nan") a.kind = Kind::kNan;
  const bool takes_value = kind == "bias" || kind == "noise";
  const auto value = map.get("value");
  if (kind && takes_value && !value) {
    state.ctx.error(map.node(), map.what() + ": a " + *kind + " fault needs value: one number or " +
                                    std::to_string(components));
  } else if (kind && !takes_value && value) {
    state.ctx.error(*map.keyNode("value"), map.what() + ": a " + *kind + " fault takes no value");
  } else if (value && kind) {
    const Range range = *kind == "noise" ? Range::kNonNegative : Range::kAny;
    const std::string what = keyWhat(map, "value");
    if (value->IsSequence()) {
      a.value =
          readNumbers(state.ctx, *value, what, components, range).value_or(std::vector<double>{});
    } else if (const auto v = readNumber(state.ctx, *value, what, range)) {
      a.value.assign(components, *v);
    }
  }
  optionalNumber(state.ctx, map, "duration", Range::kPositive, a.duration, "s");
  return a;
}

CollisionThresholdsAction parseCollisionThresholds(ParseState& state, const MapReader& map) {
  CollisionThresholdsAction a;
  if (const auto n = map.required("arm"))
    a.arm = readArm(state, *n, keyWhat(map, "arm"), true).value_or(ArmRef{});
  if (const auto n = map.get("force"))
    a.force = readArray<6>(state.ctx, *n, keyWhat(map, "force"), Range::kPositive);
  if (const auto n = map.get("torque"))
    a.torque = readArray<7>(state.ctx, *n, keyWhat(map, "torque"), Range::kPositive);
  if (const auto n = map.get("force_contact")) {
    a.force_contact = readArray<6>(state.ctx, *n, keyWhat(map, "force_contact"), Range::kPositive);
  }
  if (const auto n = map.get("torque_contact")) {
    a.torque_contact =
        readArray<7>(state.ctx, *n, keyWhat(map, "torque_contact"), Range::kPositive);
  }
  if (!map.has("force") && !map.has("torque") && !map.has("force_contact") &&
      !map.has("torque_contact")) {
    state.ctx.error(map.node(), map.what() +
                                    ": give at least one of force, torque, force_contact, "
                                    "torque_contact");
  }
  // A contact threshold above the reflex one would never report contact before the stop.
  const auto check_order = [&](const auto& contact, const auto& reflex, const char* key) {
    if (!contact || !reflex) return;
    for (std::size_t i = 0; i < contact->size(); ++i) {
      if ((*contact)[i] > (*reflex)[i]) {
        state.ctx.error(*map.get(key), map.what() + ": " + key + "[" + std::to_string(i) +
                                           "] = " + formatNumber((*contact)[i]) +
                                           " is above the reflex threshold " +
                                           formatNumber((*reflex)[i]));
        return;
      }
    }
  };
  check_order(a.force_contact, a.force, "force_contact");
  check_order(a.torque_contact, a.torque, "torque_contact");
  return a;
}

void parseAction(ParseState& state, const MapReader& map, const std::string& action, Event& event) {
  if (action == "push") {
    PushAction a;
    if (const auto n = map.required("body"))
      a.body = readBody(state, *n, keyWhat(map, "body")).value_or("");
    if (!map.has("force") && !map.has("torque")) {
      state.ctx.error(map.node(), map.what() + ": a push needs force: [x, y, z] (N) and/or torque");
    }
    if (const auto n = map.get("force"))
      a.force = readArray<3>(state.ctx, *n, keyWhat(map, "force")).value_or(Vec3{});
    if (const auto n = map.get("torque"))
      a.torque = readArray<3>(state.ctx, *n, keyWhat(map, "torque")).value_or(Vec3{});
    a.duration = requiredNumber(state.ctx, map, "duration", Range::kPositive, "s").value_or(0.0);
    event.action = a;
  } else if (action == "spawn") {
    event.action = parseSpawn(state, map);
  } else if (action == "move") {
    MoveAction a;
    if (const auto n = map.required("object"))
      a.object = readIdentifier(state.ctx, *n, keyWhat(map, "object")).value_or("");
    if (const auto n = map.required("xyz"))
      a.xyz = readArray<3>(state.ctx, *n, keyWhat(map, "xyz")).value_or(Vec3{});
    if (const auto n = map.get("rpy")) a.rpy = readArray<3>(state.ctx, *n, keyWhat(map, "rpy"));
    a.duration = requiredNumber(state.ctx, map, "duration", Range::kNonNegative, "s").value_or(0.0);
    event.action = a;
  } else if (action == "link_outage") {
    LinkOutageAction a;
    a.direction = readDirection(state, map);
    a.duration = requiredNumber(state.ctx, map, "duration", Range::kPositive, "s").value_or(0.0);
    event.action = a;
  } else if (action == "link") {
    LinkChangeAction a;
    a.direction = readDirection(state, map);
    optionalNumber(state.ctx, map, "latency", Range::kNonNegative, a.latency, "s");
    optionalNumber(state.ctx, map, "jitter", Range::kNonNegative, a.jitter, "s");
    optionalNumber(state.ctx, map, "loss", Range::kProbability, a.loss);
    optionalNumber(state.ctx, map, "reorder", Range::kProbability, a.reorder);
    optionalNumber(state.ctx, map, "duration", Range::kPositive, a.duration, "s");
    if (!map.has("latency") && !map.has("jitter") && !map.has("loss") && !map.has("reorder")) {
      state.ctx.error(map.node(), map.what() +
                                      ": a link change needs at least one of latency, "
                                      "jitter, loss, reorder");
    }
    event.action = a;
  } else if (action == "sensor_fault") {
    event.action = parseSensorFault(state, map);
  } else if (action == "device_fault") {
    DeviceFaultAction a;
    if (const auto n = map.required("device")) {
      if (auto d = readDevice(state, *n, keyWhat(map, "device"), {"arm", "ft", "hand", "glove"}))
        a.device = *d;
    }
    if (const auto n = map.required("kind")) {
      const auto k = readChoice(state.ctx, *n, keyWhat(map, "kind"), {"disconnect", "stall"});
      a.kind =
          k == "stall" ? DeviceFaultAction::Kind::kStall : DeviceFaultAction::Kind::kDisconnect;
    }
    optionalNumber(state.ctx, map, "duration", Range::kPositive, a.duration, "s");
    event.action = a;
  } else if (action == "user_stop" || action == "user_release") {
    ArmRef arm;
    if (const auto n = map.required("arm"))
      arm = readArm(state, *n, keyWhat(map, "arm"), true).value_or(ArmRef{});
    if (action == "user_stop") {
      event.action = UserStopAction{arm};
    } else {
      event.action = UserReleaseAction{arm};
    }
  } else if (action == "collision_thresholds") {
    event.action = parseCollisionThresholds(state, map);
  } else if (action == "controller_stall") {
    ControllerStallAction a;
    if (const auto n = map.required("loop")) {
      if (auto d = readDevice(state, *n, keyWhat(map, "loop"), {"arm", "ft", "hand", "glove"}))
        a.loop = *d;
    }
    a.duration = requiredNumber(state.ctx, map, "duration", Range::kPositive, "s").value_or(0.0);
    event.action = a;
  } else if (action == "mark") {
    MarkAction a;
    optionalNumber(state.ctx, map, "duration", Range::kPositive, a.duration, "s");
    event.action = a;
  }
}

bool parseEvent(ParseState& state, const MapReader& map, Event& event) {
  const std::size_t errors_before = state.ctx.errorCount();
  const auto at = map.get("at");
  const auto when = map.get("when");
  if (at && when) {
    state.ctx.error(*map.keyNode("when"), map.what() +
                                              " has two triggers (at and when); give "
                                              "exactly one");
  } else if (!at && !when) {
    state.ctx.error(map.node(), map.what() +
                                    " has no trigger; give at: <time> or when: {signal, "
                                    "above|below}");
  } else if (at) {
    event.at = readTime(state, *at, keyWhat(map, "at"));
    if (const auto delay = map.keyNode("delay")) {
      state.ctx.error(*delay, map.what() +
                                  ": delay belongs to a when trigger (with at, add it to "
                                  "the time)");
    }
  } else {
    event.when = parseCondition(state, *when, keyWhat(map, "when"));
    optionalNumber(state.ctx, map, "delay", Range::kNonNegative, event.delay, "s");
  }
  if (const auto d = map.get("description")) {
    if (auto text = readString(state.ctx, *d, keyWhat(map, "description")))
      event.description = *text;
  }
  const auto action_node = map.required("action");
  std::optional<std::string> action;
  if (action_node)
    action = readChoice(state.ctx, *action_node, keyWhat(map, "action"), actionNames());
  if (!action) {
    // Without a known action its arguments cannot be judged: only the common keys are checked.
    return false;
  }
  std::vector<std::string_view> allowed{"id", "at", "when", "delay", "action", "description"};
  for (const auto key : actionKeys(*action)) allowed.push_back(key);
  map.allowOnly(allowed);
  parseAction(state, map, *action, event);
  return state.ctx.errorCount() == errors_before;
}

}  // namespace

void parseEvents(ParseState& state, const YAML::Node& node) {
  if (!node.IsSequence()) {
    state.ctx.error(node, "events must be a list, got " + describeKind(node));
    return;
  }
  std::map<std::string, int> first_line;
  for (std::size_t i = 0; i < node.size(); ++i) {
    MapReader map(state.ctx, node[i],
                  "events[" + std::to_string(i) + "]");  // renamed once the id is read
    if (!map.valid()) continue;
    Event event;
    event.where = locationOf(map.node().Mark());
    bool ok = true;
    if (const auto id_node = map.required("id")) {
      if (auto id = readIdentifier(state.ctx, *id_node, map.what() + ": id")) {
        event.id = *id;
        const auto [seen, inserted] = first_line.emplace(*id, locationOf(id_node->Mark()).line);
        if (!inserted) {
          state.ctx.error(*id_node, "event id '" + *id + "' is used twice (first at line " +
                                        std::to_string(seen->second) + ")");
          ok = false;
        }
      } else {
        ok = false;
      }
    } else {
      ok = false;
    }
    if (!event.id.empty()) map.setWhat("event '" + event.id + "'");
    ok = parseEvent(state, map, event) && ok;
    // An event with errors is left out, but its id stays known so that criteria naming it
    // do not add a second, misleading error.
    if (!event.id.empty()) state.known_event_ids.insert(event.id);
    if (ok) state.scenario.events.push_back(std::move(event));
  }
}

}  // namespace hil::scenario::parsing
