// Scenario parser and validator: the top level of a file and the small blocks (link,
// controllers), the readers several sections share (fixtures, times, signals), and reading the
// text as YAML. The reader machinery is in yaml_reader.hpp, each larger section in its own file
// (parser_sections.hpp lists them).
#include "hil/scenario/parser.hpp"

#include <yaml-cpp/anchor.h>
#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <charconv>
#include <fstream>
#include <sstream>
#include <system_error>
#include <utility>

#include "hil/scenario/parser_sections.hpp"
#include "hil/scenario/signals.hpp"

namespace hil::scenario {

namespace fs = std::filesystem;

std::string Diagnostic::str() const {
  if (line <= 0) return file + ": " + message;
  return file + ":" + std::to_string(line) + ":" + std::to_string(column) + ": " + message;
}

std::optional<fs::path> findRepositoryRoot(const fs::path& start) {
  std::error_code ec;
  fs::path dir = fs::absolute(start, ec);
  if (ec) return std::nullopt;
  dir = dir.lexically_normal();
  // Walk up the path as written (symlinks not resolved: the folders the user sees). The bound
  // only guards against a path type that never reaches its root.
  for (int depth = 0; depth < 256; ++depth) {
    if (fs::is_directory(dir / "fixtures", ec)) return dir;
    if (!dir.has_parent_path() || dir.parent_path() == dir) break;
    dir = dir.parent_path();
  }
  return std::nullopt;
}

std::optional<fs::path> resolveFixture(const fs::path& written, const fs::path& scenario_file) {
  std::error_code ec;
  const auto is_file = [&ec](const fs::path& p) { return fs::is_regular_file(p, ec); };
  if (written.is_absolute()) {
    if (is_file(written)) return written.lexically_normal();
    return std::nullopt;
  }
  const fs::path folder = scenario_file.parent_path();
  const fs::path beside = (folder.empty() ? fs::path(".") : folder) / written;
  if (is_file(beside)) return beside.lexically_normal();
  if (const auto root = findRepositoryRoot(folder.empty() ? fs::path(".") : folder)) {
    const fs::path from_root = *root / written;
    if (is_file(from_root)) return from_root.lexically_normal();
  }
  return std::nullopt;
}

namespace parsing {

// --- what several sections read: fixtures, times, signals ------------------------------------

std::optional<fs::path> readFixture(ParseState& state, const YAML::Node& node,
                                    std::string_view what) {
  const auto written = readString(state.ctx, node, what);
  if (!written) return std::nullopt;
  if (!state.ctx.options().check_fixtures) return fs::path(*written);
  if (auto resolved = resolveFixture(*written, state.ctx.file())) return resolved;
  const fs::path folder = state.ctx.file().parent_path();
  std::string where = "looked beside the scenario";
  if (const auto root = findRepositoryRoot(folder.empty() ? fs::path(".") : folder)) {
    where += " and in the repository root " + root->string();
  } else {
    where += "; no repository root (a parent folder holding fixtures/) was found";
  }
  state.ctx.error(node, std::string(what) + " '" + *written + "' not found (" + where + ")");
  return std::nullopt;
}

std::optional<double> readTime(ParseState& state, const YAML::Node& node, std::string_view what) {
  const auto t = readNumber(state.ctx, node, what, Range::kNonNegative, "s");
  if (!t) return std::nullopt;
  if (state.duration_known && *t > state.scenario.duration) {
    state.ctx.error(node, std::string(what) + " = " + formatNumber(*t) +
                              " s is after the end of the run (duration " +
                              formatNumber(state.scenario.duration) + " s)");
    return std::nullopt;
  }
  return t;
}

namespace {

const SignalInfo* findSignal(const ParseState& state, std::string_view name) {
  for (const SignalInfo& info : state.signals) {
    if (info.name == name) return &info;
  }
  return nullptr;
}

}  // namespace

const SignalInfo* readSignal(ParseState& state, const YAML::Node& node, const std::string& what) {
  const auto text = readString(state.ctx, node, what);
  if (!text) return nullptr;
  if (const auto problem = signalNameError(*text)) {
    state.ctx.error(node, what + ": '" + *text + "': " + *problem);
    return nullptr;
  }
  const SignalInfo* info = findSignal(state, *text);
  if (info == nullptr) {
    state.ctx.error(node, what + ": '" + *text + "' is not recorded in this scenario (its device " +
                              "is none in stations, or not on that station; `hil signals` lists "
                              "the signals)");
  }
  return info;
}

std::optional<SignalCondition::Component> readComponent(ParseState& state, const MapReader& map,
                                                        const SignalInfo& signal) {
  using Kind = SignalCondition::Component::Kind;
  const auto node = map.get("component");
  if (!node) {
    if (signal.size == 1) return SignalCondition::Component{Kind::kIndex, 0};
    state.ctx.error(map.node(), map.what() + ": " + signal.name + " has " +
                                    std::to_string(signal.size) +
                                    " values; give a component (an index, norm, max or min)");
    return std::nullopt;
  }
  const std::string what = keyWhat(map, "component");
  if (node->IsScalar()) {
    const std::string& s = node->Scalar();
    if (s == "norm") return SignalCondition::Component{Kind::kNorm, 0};
    if (s == "max") return SignalCondition::Component{Kind::kMax, 0};
    if (s == "min") return SignalCondition::Component{Kind::kMin, 0};
    std::size_t index = 0;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), index);
    if (isPlainScalar(*node) && !s.empty() && ec == std::errc{} && end == s.data() + s.size()) {
      if (index < signal.size) return SignalCondition::Component{Kind::kIndex, index};
      state.ctx.error(*node, what + ": index " + s + " is out of range; " + signal.name + " has " +
                                 std::to_string(signal.size) + " values (0 .. " +
                                 std::to_string(signal.size - 1) + ")");
      return std::nullopt;
    }
  }
  state.ctx.error(
      *node, what + " must be an index (0, 1, ...), norm, max or min, got " + describeKind(*node));
  return std::nullopt;
}

namespace {

// --- link ------------------------------------------------------------------------------------

void readLinkParams(ParseState& state, const MapReader& map, LinkParams& params) {
  optionalNumber(state.ctx, map, "latency", Range::kNonNegative, params.latency, "s");
  optionalNumber(state.ctx, map, "jitter", Range::kNonNegative, params.jitter, "s");
  optionalNumber(state.ctx, map, "loss", Range::kProbability, params.loss);
  optionalNumber(state.ctx, map, "reorder", Range::kProbability, params.reorder);
}

void parseLink(ParseState& state, const YAML::Node& node) {
  MapReader link(state.ctx, node, "link");
  if (!link.valid()) return;
  link.allowOnly({"latency", "jitter", "loss", "reorder", "up", "down", "transport"});
  if (const auto t = link.get("transport")) {
    const auto v = readChoice(state.ctx, *t, keyWhat(link, "transport"), {"in_process", "udp"});
    state.scenario.link.transport = v == "udp" ? LinkTransport::kUdp : LinkTransport::kInProcess;
    state.scenario.link.transport_where = locationOf(t->Mark());
  }
  LinkParams both;
  readLinkParams(state, link, both);
  state.scenario.link.up = both;
  state.scenario.link.down = both;
  for (const auto& [key, params] :
       {std::pair{"up", &state.scenario.link.up}, std::pair{"down", &state.scenario.link.down}}) {
    if (const auto direction = link.get(key)) {
      MapReader map(state.ctx, *direction, std::string("link: ") + key);
      if (!map.valid()) continue;
      map.allowOnly({"latency", "jitter", "loss", "reorder"});
      readLinkParams(state, map, *params);
    }
  }
}

// --- controllers -----------------------------------------------------------------------------

void parseControllers(ParseState& state, const YAML::Node& node) {
  MapReader controllers(state.ctx, node, "controllers");
  if (!controllers.valid()) return;
  controllers.allowOnly({"operator", "avatar"});
  if (const auto op = controllers.get("operator")) {
    MapReader map(state.ctx, *op, "controllers: operator");
    if (map.valid()) {
      map.allowOnly({"predictive_model", "limit_avoidance", "limit_avoidance_gain", "force_gain",
                     "feedback_gain", "hand_feedback"});
      OperatorControllerOptions& o = state.scenario.controllers.operator_arm;
      if (const auto v = map.get("predictive_model")) {
        o.predictive_model = readBool(state.ctx, *v, keyWhat(map, "predictive_model"));
      }
      if (const auto v = map.get("limit_avoidance")) {
        o.limit_avoidance = readBool(state.ctx, *v, keyWhat(map, "limit_avoidance"));
      }
      optionalNumber(state.ctx, map, "limit_avoidance_gain", Range::kNonNegative,
                     o.limit_avoidance_gain);
      optionalNumber(state.ctx, map, "force_gain", Range::kNonNegative, o.force_gain);
      optionalNumber(state.ctx, map, "feedback_gain", Range::kNonNegative, o.feedback_gain);
      if (const auto v = map.get("hand_feedback")) {
        o.hand_feedback = readBool(state.ctx, *v, keyWhat(map, "hand_feedback"));
      }
    }
  }
  if (const auto av = controllers.get("avatar")) {
    MapReader map(state.ctx, *av, "controllers: avatar");
    if (map.valid()) {
      map.allowOnly({"stiffness", "damping", "init_duration", "stale_timeout", "max_command_age",
                     "recovery_delay", "recovery_retry"});
      AvatarControllerOptions& a = state.scenario.controllers.avatar_arm;
      if (const auto v = map.get("stiffness")) {
        a.stiffness = readArray<6>(state.ctx, *v, keyWhat(map, "stiffness"), Range::kNonNegative);
      }
      if (const auto v = map.get("damping")) {
        a.damping = readArray<6>(state.ctx, *v, keyWhat(map, "damping"), Range::kNonNegative);
      }
      optionalNumber(state.ctx, map, "init_duration", Range::kNonNegative, a.init_duration, "s");
      optionalNumber(state.ctx, map, "stale_timeout", Range::kPositive, a.stale_timeout, "s");
      optionalNumber(state.ctx, map, "max_command_age", Range::kPositive, a.max_command_age, "s");
      optionalNumber(state.ctx, map, "recovery_delay", Range::kNonNegative, a.recovery_delay, "s");
      optionalNumber(state.ctx, map, "recovery_retry", Range::kPositive, a.recovery_retry, "s");
    }
  }
}

// --- the file --------------------------------------------------------------------------------

/// The whole file, one block after the other (see parser_sections.hpp for their order).
void parseRoot(ParseState& state, const YAML::Node& root) {
  MapReader top(state.ctx, root, "scenario file");
  if (!top.valid()) return;
  top.allowOnly({"scenario", "description", "duration", "seed", "world", "stations", "calibration",
                 "link", "controllers", "simulation", "operator", "events", "criteria", "expect"});

  if (const auto node = top.required("scenario")) {
    if (auto name = readString(state.ctx, *node, "scenario (the name)")) {
      state.scenario.name = *name;
    }
  }
  if (const auto node = top.get("description")) {
    if (auto text = readString(state.ctx, *node, "description")) {
      state.scenario.description = *text;
    }
  }
  if (const auto d = requiredNumber(state.ctx, top, "duration", Range::kPositive, "s")) {
    state.scenario.duration = *d;
    state.duration_known = true;
  }
  if (const auto node = top.get("seed")) {
    if (const auto seed = readUnsigned(state.ctx, *node, "seed")) state.scenario.seed = *seed;
  }
  if (const auto node = top.required("world")) {
    if (auto path = readFixture(state, *node, "world file")) state.scenario.world = *path;
  }
  if (const auto node = top.get("stations")) parseStations(state, *node);
  {
    const auto node = top.get("calibration");
    parseCalibration(state, node ? &*node : nullptr);
  }
  state.signals = listSignals(state.scenario.stations);
  if (const auto node = top.get("link")) parseLink(state, *node);
  if (const auto node = top.get("controllers")) parseControllers(state, *node);
  if (const auto node = top.get("simulation")) {
    MapReader map(state.ctx, *node, "simulation");
    if (map.valid()) {
      map.allowOnly({"link_friction"});
      if (const auto v = map.get("link_friction")) {
        state.scenario.simulation.link_friction =
            readBool(state.ctx, *v, keyWhat(map, "link_friction"));
      }
    }
  }
  if (const auto node = top.get("operator")) parseOperator(state, *node);
  if (const auto node = top.get("events")) parseEvents(state, *node);
  if (const auto node = top.required("criteria")) parseCriteria(state, *node);
  if (const auto node = top.get("expect")) parseExpect(state, *node);
}

}  // namespace
}  // namespace parsing

namespace {

/// Consumes parser events and remembers where each document starts; builds nothing.
class DocumentCounter : public YAML::EventHandler {
 public:
  void OnDocumentStart(const YAML::Mark& mark) override { starts.push_back(mark); }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
  void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
  void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t,
                const std::string&) override {}
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {}
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                  YAML::EmitterStyle::value) override {}
  void OnMapEnd() override {}

  std::vector<YAML::Mark> starts;
};

/// Anything after the first YAML document: a second document, or text the parser cannot get
/// past. YAML::LoadAll is not used: on a stray ',' outside any collection yaml-cpp 0.7 yields
/// empty documents without consuming anything, and LoadAll never returns (found by
/// tests/fuzz/scenario_fuzz.cpp). Asking the parser for at most two documents is bounded.
struct Trailing {
  YAML::Mark where;
  bool stuck{false};  ///< the parser made no progress: a stray flow indicator
};

std::optional<Trailing> afterFirstDocument(const std::string& text) {
  std::istringstream in(text);
  YAML::Parser parser(in);
  DocumentCounter counter;
  if (!parser.HandleNextDocument(counter)) return std::nullopt;
  if (!parser.HandleNextDocument(counter) || counter.starts.size() < 2) return std::nullopt;
  const YAML::Mark& first = counter.starts[0];
  const YAML::Mark& second = counter.starts[1];
  return Trailing{second, second.pos == first.pos};
}

}  // namespace

ParseResult parseScenarioText(std::string_view text, const fs::path& file,
                              const ParseOptions& options) {
  parsing::Context ctx(file.string(), file, options);
  ParseResult result;
  Scenario scenario;
  scenario.file = file;
  const std::string content(text);
  try {
    const YAML::Node root = YAML::Load(content);  // the first document only
    if (const auto trailing = afterFirstDocument(content)) {
      if (trailing->stuck) {
        ctx.error(trailing->where,
                  "YAML syntax error: unexpected ',', ']' or '}' outside a "
                  "list or mapping");
        result.errors = ctx.takeErrors();
        return result;
      }
      ctx.error(trailing->where, "a scenario file holds one YAML document; this is a second one");
    }
    if (root.IsNull()) {
      ctx.error(YAML::Mark(),
                "the file is empty; a scenario needs at least scenario, duration, "
                "world and criteria");
    } else {
      parsing::ParseState state{ctx, scenario};
      parsing::parseRoot(state, root);
    }
  } catch (const YAML::DeepRecursion& e) {
    // yaml-cpp stops at 500 nested collections (its stack guard) and says only "bad file".
    ctx.error(e.mark, "YAML nesting is too deep (" + std::to_string(e.depth()) +
                          " levels of lists or mappings; a scenario needs fewer than 10)");
  } catch (const YAML::Exception& e) {
    // ParserException carries the position; e.msg is the message alone.
    ctx.error(e.mark, "YAML syntax error: " + e.msg);
  } catch (const std::exception& e) {
    ctx.error(YAML::Mark::null_mark(), std::string("cannot read the file: ") + e.what());
  }
  result.errors = ctx.takeErrors();
  if (result.errors.empty()) result.scenario = std::move(scenario);
  return result;
}

ParseResult parseScenarioFile(const fs::path& file, const ParseOptions& options) {
  std::error_code ec;
  if (fs::is_directory(file, ec)) {
    return ParseResult{std::nullopt, {Diagnostic{file.string(), 0, 0, "is a directory"}}};
  }
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    return ParseResult{std::nullopt,
                       {Diagnostic{file.string(), 0, 0,
                                   "cannot open the file (missing or not "
                                   "readable)"}}};
  }
  std::ostringstream content;
  content << in.rdbuf();
  return parseScenarioText(content.str(), file, options);
}

}  // namespace hil::scenario
