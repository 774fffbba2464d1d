// The criteria block: what a run must show, each criterion type with its own keys, naming the
// events, arms, devices and signals the sections before it defined.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "hil/scenario/parser_sections.hpp"

namespace hil::scenario::parsing {

namespace {

std::optional<Side> readSide(ParseState& state, const YAML::Node& node, const std::string& what) {
  const auto choice = readChoice(state.ctx, node, what, {"left", "right"});
  if (!choice) return std::nullopt;
  return sideOf(*choice);
}

const std::vector<std::string_view>& criterionTypes() {
  static const std::vector<std::string_view> kTypes{
      "reflex", "no_reflex",     "recovered", "tracking",    "holds_pose", "feedback",
      "brake",  "within_limits", "grasp",     "object_pose", "signal",     "lead"};
  return kTypes;
}

std::vector<std::string_view> criterionKeys(std::string_view type) {
  if (type == "reflex" || type == "recovered") return {"arm", "after", "within"};
  if (type == "no_reflex" || type == "within_limits") return {"arm", "during"};
  if (type == "tracking") return {"arm", "max_error", "max_angle", "during"};
  if (type == "holds_pose") return {"arm", "during", "max_drift"};
  if (type == "feedback") return {"side", "min_force", "after", "within"};
  if (type == "brake") return {"side", "finger", "engaged", "after", "within"};
  if (type == "grasp") return {"object", "hand", "during"};
  if (type == "object_pose") return {"object", "xyz", "tolerance", "at"};
  if (type == "signal") return {"signal", "component", "min", "max", "reaches", "during"};
  if (type == "lead") {
    return {"signal",   "reference", "component", "min_lead",
            "max_lead", "max_error", "search",    "during"};
  }
  return {};
}

/// An event id that exists (events are parsed before criteria).
std::string readEventRef(ParseState& state, const YAML::Node& node, const std::string& what) {
  const auto id = readString(state.ctx, node, what);
  if (!id) return {};
  if (state.known_event_ids.count(*id) == 0) {
    std::vector<std::string_view> ids(state.known_event_ids.begin(), state.known_event_ids.end());
    state.ctx.error(
        node, what + ": no event has the id '" + *id + "'" + suggestion(*id, ids) +
                  (ids.empty() ? " (the scenario has no events)" : "; events: " + joined(ids)));
  }
  return *id;
}

Window readWindow(ParseState& state, const MapReader& map, bool required) {
  Window w;
  const auto node = required ? map.required("during") : map.get("during");
  if (!node) return w;
  const std::string what = keyWhat(map, "during");
  if (node->IsSequence()) {
    const auto times = readNumbers(state.ctx, *node, what, 2, Range::kNonNegative);
    if (!times) return w;
    w.kind = Window::Kind::kTimes;
    w.t0 = (*times)[0];
    w.t1 = (*times)[1];
    if (w.t0 >= w.t1) {
      state.ctx.error(*node, what + ": the window [" + formatNumber(w.t0) + ", " +
                                 formatNumber(w.t1) + "] must end after it starts");
    } else if (state.duration_known && w.t1 > state.scenario.duration) {
      state.ctx.error((*node)[1], what + ": the window ends at " + formatNumber(w.t1) +
                                      " s, after the end of the run (duration " +
                                      formatNumber(state.scenario.duration) + " s)");
    }
    return w;
  }
  if (node->IsScalar()) {
    w.kind = Window::Kind::kEvent;
    w.event = readEventRef(state, *node, what);
    return w;
  }
  state.ctx.error(*node, what + " must be [t0, t1] (s) or an event id, got " + describeKind(*node));
  return w;
}

LeadCriterion parseLead(ParseState& state, const MapReader& m) {
  LeadCriterion c;
  const SignalInfo* signal = nullptr;
  const SignalInfo* reference = nullptr;
  if (const auto n = m.required("signal")) signal = readSignal(state, *n, keyWhat(m, "signal"));
  if (const auto n = m.required("reference")) {
    reference = readSignal(state, *n, keyWhat(m, "reference"));
  }
  c.component_given = m.has("component");
  if (signal != nullptr && reference != nullptr) {
    c.signal = signal->name;
    c.reference = reference->name;
    if (signal->size != reference->size) {
      state.ctx.error(*m.get("reference"), keyWhat(m, "reference") + ": " + reference->name +
                                               " has " + std::to_string(reference->size) +
                                               " values and " + signal->name + " " +
                                               std::to_string(signal->size) +
                                               "; the component picks the same one of both");
    } else if (const auto comp = readComponent(state, m, *signal)) {
      c.component = *comp;
    }
  }
  c.min_lead = requiredNumber(state.ctx, m, "min_lead", Range::kAny, "s").value_or(0.0);
  optionalNumber(state.ctx, m, "max_lead", Range::kAny, c.max_lead, "s");
  c.max_error = requiredNumber(state.ctx, m, "max_error", Range::kPositive).value_or(1.0);
  optionalNumber(state.ctx, m, "search", Range::kPositive, c.search, "s");
  if (c.max_lead && *c.max_lead < c.min_lead) {
    state.ctx.error(*m.get("max_lead"), keyWhat(m, "max_lead") + " = " + formatNumber(*c.max_lead) +
                                            " s is below min_lead = " + formatNumber(c.min_lead) +
                                            " s");
  }
  const double largest = std::max(std::abs(c.min_lead), c.max_lead ? std::abs(*c.max_lead) : 0.0);
  if (largest > c.search) {
    state.ctx.error(m.get("search").value_or(m.node()),
                    m.what() + ": search = " + formatNumber(c.search) +
                        " s does not reach the lead asked for (" + formatNumber(largest) +
                        " s); raise search");
  }
  c.during = readWindow(state, m, true);
  if (c.during.kind == Window::Kind::kEvent) {
    state.ctx.error(*m.get("during"), keyWhat(m, "during") +
                                          ": a lead criterion needs a window of times [t0, t1] "
                                          "(the reference is recorded around it)");
  } else if (c.during.kind == Window::Kind::kTimes && c.during.t0 < c.during.t1) {
    if (c.during.t0 - c.search < -1e-9) {
      state.ctx.error(*m.get("during"), keyWhat(m, "during") + ": the window starts at " +
                                            formatNumber(c.during.t0) + " s, less than search (" +
                                            formatNumber(c.search) +
                                            " s) after the start: the reference is needed from "
                                            "t0 - search on");
    } else if (state.duration_known && c.during.t1 + c.search > state.scenario.duration + 1e-9) {
      state.ctx.error(*m.get("during"), keyWhat(m, "during") + ": the window ends at " +
                                            formatNumber(c.during.t1) + " s, less than search (" +
                                            formatNumber(c.search) +
                                            " s) before the end of the run (duration " +
                                            formatNumber(state.scenario.duration) +
                                            " s): the reference is needed up to t1 + search");
    }
  }
  return c;
}

CriterionSpec parseCriterion(ParseState& state, const MapReader& m, const std::string& type) {
  const auto arm = [&](bool allow_all, std::optional<Station> only = std::nullopt) {
    const auto n = m.required("arm");
    if (!n) return ArmRef{};
    return readArm(state, *n, keyWhat(m, "arm"), allow_all, only).value_or(ArmRef{});
  };
  const auto after = [&] {
    const auto n = m.required("after");
    return n ? readEventRef(state, *n, keyWhat(m, "after")) : std::string{};
  };
  const auto positive = [&](std::string_view key, std::string_view unit) {
    return requiredNumber(state.ctx, m, key, Range::kPositive, unit).value_or(0.0);
  };
  const auto side = [&](const char* key) {
    const auto n = m.required(key);
    if (!n) return Side::kRight;
    return readSide(state, *n, keyWhat(m, key)).value_or(Side::kRight);
  };
  const auto object = [&] {
    const auto n = m.required("object");
    return n ? readIdentifier(state.ctx, *n, keyWhat(m, "object")).value_or("") : std::string{};
  };

  if (type == "reflex") {
    ReflexCriterion c{arm(false), after(), 0.0};
    c.within = positive("within", "s");
    return c;
  }
  if (type == "recovered") {
    RecoveredCriterion c{arm(false), after(), 0.0};
    c.within = positive("within", "s");
    return c;
  }
  if (type == "no_reflex") return NoReflexCriterion{arm(true), readWindow(state, m, false)};
  if (type == "within_limits") return WithinLimitsCriterion{arm(true), readWindow(state, m, false)};
  if (type == "tracking") {
    TrackingCriterion c;
    c.arm = arm(false, Station::kAvatar);
    c.max_error = positive("max_error", "m");
    optionalNumber(state.ctx, m, "max_angle", Range::kPositive, c.max_angle, "rad");
    c.during = readWindow(state, m, false);
    return c;
  }
  if (type == "holds_pose") {
    HoldsPoseCriterion c;
    c.arm = arm(false);
    c.during = readWindow(state, m, true);
    c.max_drift = positive("max_drift", "m");
    return c;
  }
  if (type == "feedback") {
    FeedbackCriterion c;
    c.side = side("side");
    const YAML::Node side_node = m.get("side").value_or(m.node());
    if (!state.scenario.stations.binding(Station::kOperator, c.side, DeviceKind::kArm).present()) {
      state.ctx.error(side_node, m.what() + ": the operator's " + toString(c.side) +
                                     " arm, which renders the feedback, is none in stations");
    }
    c.min_force = positive("min_force", "N");
    c.after = after();
    c.within = positive("within", "s");
    return c;
  }
  if (type == "brake") {
    BrakeCriterion c;
    c.side = side("side");
    if (!state.scenario.stations.binding(Station::kOperator, c.side, DeviceKind::kGlove)
             .present()) {
      state.ctx.error(
          m.get("side").value_or(m.node()),
          m.what() + ": the operator's " + toString(c.side) + " glove is none in stations");
    }
    if (const auto n = m.required("finger")) {
      const auto f = readChoice(state.ctx, *n, keyWhat(m, "finger"),
                                {"thumb", "index", "middle", "ring", "pinky", "all"});
      const std::vector<std::string_view> order{"thumb", "index", "middle", "ring", "pinky"};
      if (f && *f != "all") {
        c.finger =
            static_cast<std::size_t>(std::find(order.begin(), order.end(), *f) - order.begin());
      }
    }
    if (const auto n = m.required("engaged"))
      c.engaged = readBool(state.ctx, *n, keyWhat(m, "engaged")).value_or(true);
    c.after = after();
    c.within = positive("within", "s");
    return c;
  }
  if (type == "grasp") {
    GraspCriterion c;
    c.object = object();
    if (const auto n = m.required("hand")) {
      if (const auto a = readArm(state, *n, keyWhat(m, "hand"), false, Station::kAvatar))
        c.hand = a->side;
    }
    c.during = readWindow(state, m, true);
    return c;
  }
  if (type == "object_pose") {
    ObjectPoseCriterion c;
    c.object = object();
    if (const auto n = m.required("xyz"))
      c.xyz = readArray<3>(state.ctx, *n, keyWhat(m, "xyz")).value_or(Vec3{});
    c.tolerance = positive("tolerance", "m");
    if (const auto n = m.required("at")) c.at = readTime(state, *n, keyWhat(m, "at")).value_or(0.0);
    return c;
  }
  if (type == "lead") return parseLead(state, m);
  // signal
  SignalCriterion c;
  if (const auto n = m.required("signal")) {
    if (const SignalInfo* info = readSignal(state, *n, keyWhat(m, "signal"))) {
      c.signal = info->name;
      c.component_given = m.has("component");
      if (const auto comp = readComponent(state, m, *info)) c.component = *comp;
    }
  }
  optionalNumber(state.ctx, m, "min", Range::kAny, c.min);
  optionalNumber(state.ctx, m, "max", Range::kAny, c.max);
  optionalNumber(state.ctx, m, "reaches", Range::kAny, c.reaches);
  if (!m.has("min") && !m.has("max") && !m.has("reaches")) {
    state.ctx.error(m.node(), m.what() + ": give min, max and/or reaches");
  } else if (c.min && c.max && *c.min > *c.max) {
    state.ctx.error(*m.get("max"), m.what() + ": max = " + formatNumber(*c.max) +
                                       " is below min = " + formatNumber(*c.min));
  }
  c.during = readWindow(state, m, false);
  return c;
}

}  // namespace

void parseCriteria(ParseState& state, const YAML::Node& node) {
  if (!node.IsSequence()) {
    state.ctx.error(node, "criteria must be a list, got " + describeKind(node));
    return;
  }
  if (node.size() == 0) {
    state.ctx.error(node, "criteria is empty; a scenario must check at least one thing");
    return;
  }
  std::map<std::string, int> first_line;
  for (std::size_t i = 0; i < node.size(); ++i) {
    MapReader map(state.ctx, node[i], "criteria[" + std::to_string(i) + "]");
    if (!map.valid()) continue;
    const std::size_t errors_before = state.ctx.errorCount();
    Criterion criterion;
    criterion.where = locationOf(map.node().Mark());
    std::optional<std::string> type;
    if (const auto t = map.required("type")) {
      type = readChoice(state.ctx, *t, keyWhat(map, "type"), criterionTypes());
    }
    YAML::Node id_at = map.node();
    if (const auto id_node = map.get("id")) {
      id_at = *id_node;
      criterion.id = readIdentifier(state.ctx, *id_node, keyWhat(map, "id")).value_or("");
    } else if (type) {
      criterion.id = *type + "-" + std::to_string(i + 1);
    }
    if (!criterion.id.empty()) {
      state.known_criterion_ids.insert(criterion.id);
      const auto [seen, inserted] = first_line.emplace(criterion.id, locationOf(id_at.Mark()).line);
      if (!inserted) {
        state.ctx.error(id_at, "criterion id '" + criterion.id + "' is used twice (first at line " +
                                   std::to_string(seen->second) + ")");
      }
    }
    if (const auto d = map.get("description")) {
      criterion.description = readString(state.ctx, *d, keyWhat(map, "description")).value_or("");
    }
    if (!type) continue;
    if (!criterion.id.empty()) map.setWhat("criterion '" + criterion.id + "'");
    std::vector<std::string_view> allowed{"id", "type", "description"};
    for (const auto key : criterionKeys(*type)) allowed.push_back(key);
    map.allowOnly(allowed);
    criterion.spec = parseCriterion(state, map, *type);
    if (state.ctx.errorCount() == errors_before)
      state.scenario.criteria.push_back(std::move(criterion));
  }
}

void parseExpect(ParseState& state, const YAML::Node& node) {
  MapReader expect(state.ctx, node, "expect");
  if (!expect.valid()) return;
  expect.allowOnly({"fail"});
  const auto fail = expect.required("fail");
  if (!fail) return;
  const std::string what = keyWhat(expect, "fail");
  if (!fail->IsSequence() || fail->size() == 0) {
    state.ctx.error(
        *fail, what + " must be a list of one or more criterion ids, not " + describeKind(*fail));
    return;
  }
  std::vector<std::string_view> ids(state.known_criterion_ids.begin(),
                                    state.known_criterion_ids.end());
  std::vector<std::string>& out = state.scenario.expect_fail;
  for (std::size_t i = 0; i < fail->size(); ++i) {
    const YAML::Node item = (*fail)[i];
    const auto id = readIdentifier(state.ctx, item, what + "[" + std::to_string(i) + "]");
    if (!id) continue;
    if (state.known_criterion_ids.count(*id) == 0) {
      state.ctx.error(item, what + ": no criterion has the id '" + *id + "'" +
                                suggestion(*id, ids) + "; criteria: " + joined(ids));
    } else if (std::find(out.begin(), out.end(), *id) != out.end()) {
      state.ctx.error(item, what + ": criterion '" + *id + "' is listed twice");
    } else {
      out.push_back(*id);
    }
  }
  state.scenario.has_expect = true;
}

}  // namespace hil::scenario::parsing
