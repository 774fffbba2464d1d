// The operator block: the modelled human of each side, scripted by hand and finger keyframes or
// by a recorded motion, and the spring that couples its hand to the arm.
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "hil/scenario/parser_sections.hpp"

namespace hil::scenario::parsing {

namespace {

/// A list of keyframe mappings; calls `each` with each keyframe's reader and its time.
template <class Each>
void forEachKeyframe(ParseState& state, const YAML::Node& node, const std::string& what,
                     Each each) {
  if (!node.IsSequence()) {
    state.ctx.error(
        node, what + " must be a list of keyframes ({t: ..., ...}), got " + describeKind(node));
    return;
  }
  std::optional<double> previous_t;
  for (std::size_t i = 0; i < node.size(); ++i) {
    MapReader frame(state.ctx, node[i], what + "[" + std::to_string(i) + "]");
    if (!frame.valid()) continue;
    std::optional<double> t;
    if (const auto t_node = frame.required("t")) {
      t = readNumber(state.ctx, *t_node, keyWhat(frame, "t"), Range::kNonNegative, "s");
      if (t && previous_t && *t <= *previous_t) {
        state.ctx.error(*t_node, keyWhat(frame, "t") + " = " + formatNumber(*t) +
                                     " s must be later than the keyframe before (t = " +
                                     formatNumber(*previous_t) + " s)");
      }
      if (t) previous_t = t;
    }
    each(frame, t.value_or(0.0));
  }
}

void parseHandKeyframes(ParseState& state, const YAML::Node& node, const std::string& what,
                        std::vector<HandKeyframe>& out) {
  forEachKeyframe(state, node, what, [&](const MapReader& frame, double t) {
    frame.allowOnly({"t", "pose", "xyz", "rpy", "offset"});
    HandKeyframe key;
    key.t = t;
    key.where = locationOf(frame.node().Mark());
    const bool has_pose = frame.has("pose");
    const bool has_xyz = frame.has("xyz") || frame.has("rpy");
    const bool has_offset = frame.has("offset");
    const int forms = int{has_pose} + int{has_xyz} + int{has_offset};
    if (forms != 1) {
      state.ctx.error(frame.node(), frame.what() +
                                        ": give exactly one target: pose: start, "
                                        "xyz with rpy, or offset");
      return;
    }
    if (has_pose) {
      const auto pose = frame.get("pose");
      if (pose && readChoice(state.ctx, *pose, keyWhat(frame, "pose"), {"start"})) {
        key.kind = HandKeyframe::Kind::kStart;
        out.push_back(key);
      }
    } else if (has_offset) {
      const auto offset = frame.get("offset");
      if (!offset) return;
      if (const auto v = readArray<3>(state.ctx, *offset, keyWhat(frame, "offset"))) {
        key.kind = HandKeyframe::Kind::kOffset;
        key.xyz = *v;
        out.push_back(key);
      }
    } else {
      const auto xyz = frame.required("xyz");
      const auto rpy = frame.required("rpy");
      std::optional<Vec3> p;
      std::optional<Vec3> r;
      if (xyz) p = readArray<3>(state.ctx, *xyz, keyWhat(frame, "xyz"));
      if (rpy) r = readArray<3>(state.ctx, *rpy, keyWhat(frame, "rpy"));
      if (p && r) {
        key.kind = HandKeyframe::Kind::kAbsolute;
        key.xyz = *p;
        key.rpy = *r;
        out.push_back(key);
      }
    }
  });
}

void parseFingerKeyframes(ParseState& state, const YAML::Node& node, const std::string& what,
                          std::vector<FingerKeyframe>& out) {
  forEachKeyframe(state, node, what, [&](const MapReader& frame, double t) {
    frame.allowOnly({"t", "flexion"});
    const auto flexion = frame.required("flexion");
    if (!flexion) return;
    FingerKeyframe key;
    key.t = t;
    key.where = locationOf(frame.node().Mark());
    const std::string flexion_what = keyWhat(frame, "flexion");
    if (flexion->IsSequence()) {
      const auto v = readArray<5>(state.ctx, *flexion, flexion_what, Range::kUnit);
      if (!v) return;
      key.flexion = *v;
    } else if (flexion->IsScalar()) {
      const auto v = readNumber(state.ctx, *flexion, flexion_what, Range::kUnit);
      if (!v) return;
      key.flexion.fill(*v);
    } else {
      state.ctx.error(*flexion, flexion_what +
                                    " must be one number for all fingers or 5 (thumb .. "
                                    "pinky), got " +
                                    describeKind(*flexion));
      return;
    }
    out.push_back(key);
  });
}

/// The control mode (`input`) and, for a VR controller, its trigger, button and closed pose.
void parseInput(ParseState& state, const MapReader& map, OperatorSide& out) {
  if (const auto input = map.get("input")) {
    const auto choice = readChoice(state.ctx, *input, keyWhat(map, "input"),
                                   {"haptics", "no_haptics", "vr_controller"});
    if (choice == "no_haptics") out.input = OperatorInput::kNoHaptics;
    if (choice == "vr_controller") out.input = OperatorInput::kVrController;
  }
  const bool vr = out.input == OperatorInput::kVrController;
  for (const char* key : {"trigger", "button", "closed"}) {
    if (const auto node = map.keyNode(key); node && !vr) {
      state.ctx.error(
          *node, map.what() + ": " + key + " belongs to a VR controller (input: vr_controller)");
    }
  }
  if (!vr) return;
  if (const auto trigger = map.get("trigger")) {
    const std::string what = keyWhat(map, "trigger");
    if (!trigger->IsSequence()) {
      state.ctx.error(*trigger, what + " must be a list of [press, release] times, got " +
                                    describeKind(*trigger));
    } else {
      double last = -1.0;
      for (std::size_t i = 0; i < trigger->size(); ++i) {
        const std::string item = what + "[" + std::to_string(i) + "]";
        const auto v = readArray<2>(state.ctx, (*trigger)[i], item, Range::kNonNegative);
        if (!v) continue;
        if ((*v)[1] <= (*v)[0] || (*v)[0] <= last) {
          state.ctx.error((*trigger)[i], item +
                                             ": the release must follow the press, and the press "
                                             "the release before it");
          continue;
        }
        last = (*v)[1];
        out.trigger.push_back(*v);
      }
    }
  }
  if (const auto button = map.get("button")) {
    const std::string what = keyWhat(map, "button");
    if (!button->IsSequence()) {
      state.ctx.error(*button,
                      what + " must be a list of press times, got " + describeKind(*button));
    } else {
      for (std::size_t i = 0; i < button->size(); ++i) {
        const std::string item = what + "[" + std::to_string(i) + "]";
        const auto t = readNumber(state.ctx, (*button)[i], item, Range::kNonNegative, "s");
        if (!t) continue;
        if (!out.button.empty() && *t <= out.button.back()) {
          state.ctx.error((*button)[i], item + " must be later than the press before it");
          continue;
        }
        out.button.push_back(*t);
      }
    }
  }
  if (const auto closed = map.get("closed")) {
    if (const auto v = readArray<5>(state.ctx, *closed, keyWhat(map, "closed"), Range::kUnit)) {
      out.closed = *v;
    }
  }
}

void parseOperatorSide(ParseState& state, const YAML::Node& node, Side side, OperatorSide& out) {
  MapReader map(state.ctx, node, std::string("operator: ") + toString(side));
  if (!map.valid()) return;
  out.scripted = true;
  map.allowOnly({"hand", "fingers", "motion", "stiffness", "damping", "rotational_stiffness",
                 "rotational_damping", "input", "trigger", "button", "closed"});
  parseInput(state, map, out);
  if (const auto motion = map.get("motion")) {
    for (const char* exclusive : {"hand", "fingers"}) {
      if (const auto key = map.keyNode(exclusive)) {
        state.ctx.error(*key, map.what() + ": " + exclusive +
                                  " cannot be combined with motion (the recording gives the hand "
                                  "pose and the fingers)");
      }
    }
    if (auto path = readFixture(state, *motion, map.what() + ": motion file")) out.motion = *path;
  }
  optionalNumber(state.ctx, map, "stiffness", Range::kPositive, out.stiffness, "N/m");
  optionalNumber(state.ctx, map, "damping", Range::kNonNegative, out.damping, "N s/m");
  optionalNumber(state.ctx, map, "rotational_stiffness", Range::kPositive, out.rotational_stiffness,
                 "Nm/rad");
  optionalNumber(state.ctx, map, "rotational_damping", Range::kNonNegative, out.rotational_damping,
                 "Nm s/rad");
  if (const auto hand = map.get("hand"))
    parseHandKeyframes(state, *hand, map.what() + ": hand", out.hand);
  if (const auto fingers = map.get("fingers")) {
    parseFingerKeyframes(state, *fingers, map.what() + ": fingers", out.fingers);
  }
}

}  // namespace

void parseOperator(ParseState& state, const YAML::Node& node) {
  MapReader op(state.ctx, node, "operator");
  if (!op.valid()) return;
  op.allowOnly({"left", "right"});
  for (const Side side : kSides) {
    if (const auto side_node = op.get(toString(side))) {
      parseOperatorSide(state, *side_node, side,
                        state.scenario.operator_script.sides[static_cast<std::size_t>(side)]);
    }
  }
}

}  // namespace hil::scenario::parsing
