// Scenario parser and validator. The structure: a Context collects diagnostics; MapReader wraps
// one YAML mapping (rejects duplicate and unknown keys, reports missing ones); read* functions
// convert one value or report why they cannot. Each parse* function handles one block of the
// format and keeps going after an error, so that a file's mistakes are reported together.
#include "hil/scenario/parser.hpp"

#include <yaml-cpp/anchor.h>
#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <system_error>
#include <utility>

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

namespace {

SourceLocation locationOf(const YAML::Mark& mark) {
  if (mark.is_null() || mark.line < 0) return {};
  return {mark.line + 1, mark.column + 1};
}

std::string describeKind(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Map: return "a mapping";
    case YAML::NodeType::Sequence: return "a list";
    case YAML::NodeType::Scalar: return "'" + node.Scalar() + "'";
    case YAML::NodeType::Null: return "nothing";
    case YAML::NodeType::Undefined: return "nothing";
  }
  return "?";
}

std::string formatNumber(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

std::size_t editDistance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

std::string joined(const std::vector<std::string_view>& names) {
  std::string out;
  for (const auto name : names) {
    if (!out.empty()) out += ", ";
    out += name;
  }
  return out;
}

/// " (did you mean 'x'?)" for a near miss among `known`, else "".
std::string suggestion(std::string_view word, const std::vector<std::string_view>& known) {
  std::string_view best;
  std::size_t best_distance = 3;  // only suggest close misses: typos, not other words
  for (const auto candidate : known) {
    const std::size_t d = editDistance(word, candidate);
    if (d < best_distance) {
      best_distance = d;
      best = candidate;
    }
  }
  return best.empty() ? std::string{} : " (did you mean '" + std::string(best) + "'?)";
}

bool isIdentifier(std::string_view s) {
  return !s.empty() && s.size() <= 128 && std::all_of(s.begin(), s.end(), [](char c) {
           return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                  c == '_' || c == '-' || c == '.';
         });
}

class Context {
 public:
  Context(std::string file_name, fs::path file, ParseOptions options)
      : file_name_(std::move(file_name)), file_(std::move(file)), options_(options) {}

  void error(const YAML::Mark& mark, std::string message) {
    const SourceLocation where = locationOf(mark);
    errors_.push_back(Diagnostic{file_name_, where.line, where.column, std::move(message)});
  }
  void error(const YAML::Node& node, std::string message) { error(node.Mark(), std::move(message)); }

  [[nodiscard]] std::vector<Diagnostic> takeErrors() {
    std::stable_sort(errors_.begin(), errors_.end(), [](const Diagnostic& a, const Diagnostic& b) {
      return std::pair(a.line, a.column) < std::pair(b.line, b.column);
    });
    return std::move(errors_);
  }
  [[nodiscard]] std::size_t errorCount() const noexcept { return errors_.size(); }
  [[nodiscard]] const fs::path& file() const noexcept { return file_; }
  [[nodiscard]] const ParseOptions& options() const noexcept { return options_; }

 private:
  std::string file_name_;
  fs::path file_;
  ParseOptions options_;
  std::vector<Diagnostic> errors_;
};

/// One YAML mapping of the format. `what` names it in messages ("event 'push'").
class MapReader {
 public:
  MapReader(Context& ctx, const YAML::Node& node, std::string what)
      : ctx_(ctx), node_(node), what_(std::move(what)) {
    if (!node.IsMap()) {
      ctx_.error(node, what_ + " must be a mapping (key: value), got " + describeKind(node));
      valid_ = false;
      return;
    }
    std::map<std::string, YAML::Mark> first_seen;
    for (auto it = node.begin(); it != node.end(); ++it) {
      const YAML::Node key = it->first;
      if (!key.IsScalar()) {
        ctx_.error(key, what_ + ": a key must be a plain name, got " + describeKind(key));
        continue;
      }
      const auto [seen, inserted] = first_seen.emplace(key.Scalar(), key.Mark());
      if (!inserted) {
        ctx_.error(key, what_ + ": duplicate key '" + key.Scalar() + "' (first at line " +
                            std::to_string(locationOf(seen->second).line) + ")");
        continue;
      }
      entries_.push_back(Entry{key.Scalar(), key, it->second});
    }
  }

  [[nodiscard]] bool valid() const noexcept { return valid_; }
  [[nodiscard]] const YAML::Node& node() const noexcept { return node_; }
  [[nodiscard]] const std::string& what() const noexcept { return what_; }
  /// Once the mapping's id is known, messages name it ("event 'push'" for "events[2]").
  void setWhat(std::string what) { what_ = std::move(what); }

  [[nodiscard]] bool has(std::string_view key) const { return find(key) != nullptr; }

  /// The key's value. `key:` with nothing after it is reported here, at the key (yaml-cpp
  /// puts an empty value's mark at the start of the next line, which would mislead).
  [[nodiscard]] std::optional<YAML::Node> get(std::string_view key) const {
    const Entry* entry = find(key);
    if (entry == nullptr) return std::nullopt;
    if (entry->value.IsNull()) {
      if (!entry->null_reported) {
        ctx_.error(entry->key, what_ + ": '" + entry->name + "' has no value");
        entry->null_reported = true;
      }
      return std::nullopt;
    }
    return entry->value;
  }

  /// The key node itself: errors about the key's presence point at it.
  [[nodiscard]] std::optional<YAML::Node> keyNode(std::string_view key) const {
    const Entry* entry = find(key);
    if (entry == nullptr) return std::nullopt;
    return entry->key;
  }

  [[nodiscard]] std::optional<YAML::Node> required(std::string_view key) const {
    auto value = get(key);
    if (!value && valid_ && find(key) == nullptr) {
      ctx_.error(node_, what_ + ": missing required key '" + std::string(key) + "'");
    }
    return value;
  }

  /// Reports every key not in `allowed`.
  void allowOnly(const std::vector<std::string_view>& allowed) const {
    for (const Entry& entry : entries_) {
      if (std::find(allowed.begin(), allowed.end(), entry.name) != allowed.end()) continue;
      ctx_.error(entry.key, what_ + ": unknown key '" + entry.name + "'" +
                                suggestion(entry.name, allowed) + "; expected one of: " +
                                joined(allowed));
    }
  }

 private:
  struct Entry {
    std::string name;
    YAML::Node key;
    YAML::Node value;
    mutable bool null_reported{false};
  };
  [[nodiscard]] const Entry* find(std::string_view key) const {
    for (const Entry& entry : entries_) {
      if (entry.name == key) return &entry;
    }
    return nullptr;
  }

  Context& ctx_;
  YAML::Node node_;
  std::string what_;
  bool valid_{true};
  std::vector<Entry> entries_;
};

// ---------------------------------------------------------------------------------------------
// Scalars

/// A plain (unquoted) scalar or one explicitly tagged as a number: a quoted "5" is text.
bool isPlainScalar(const YAML::Node& node) {
  return node.IsScalar() && (node.Tag() == "?" || node.Tag() == "tag:yaml.org,2002:float" ||
                             node.Tag() == "tag:yaml.org,2002:int");
}

std::optional<double> parseDouble(std::string_view text) {
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  if (text.empty()) return std::nullopt;
  // from_chars also reads "inf" and "nan"; a scenario never means either.
  double value = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc{} || end != text.data() + text.size() || !std::isfinite(value)) {
    return std::nullopt;
  }
  return value;
}

std::optional<double> readNumber(Context& ctx, const YAML::Node& node, std::string_view what) {
  if (isPlainScalar(node)) {
    if (const auto value = parseDouble(node.Scalar())) return value;
  }
  ctx.error(node, std::string(what) + " must be a number, got " + describeKind(node));
  return std::nullopt;
}

enum class Range : std::uint8_t { kAny, kNonNegative, kPositive, kProbability, kUnit };

std::optional<double> readNumber(Context& ctx, const YAML::Node& node, std::string_view what,
                                 Range range, std::string_view unit = {}) {
  const auto value = readNumber(ctx, node, what);
  if (!value) return std::nullopt;
  const std::string suffix = unit.empty() ? std::string{} : " " + std::string(unit);
  const std::string got = ", got " + formatNumber(*value) + suffix;
  switch (range) {
    case Range::kAny: break;
    case Range::kNonNegative:
      if (*value < 0.0) {
        ctx.error(node, std::string(what) + " must not be negative" + got);
        return std::nullopt;
      }
      break;
    case Range::kPositive:
      if (*value <= 0.0) {
        ctx.error(node, std::string(what) + " must be greater than 0" + got);
        return std::nullopt;
      }
      break;
    case Range::kProbability:
      if (*value < 0.0 || *value > 1.0) {
        ctx.error(node, std::string(what) + " is a probability: it must lie in [0, 1]" + got);
        return std::nullopt;
      }
      break;
    case Range::kUnit:
      if (*value < 0.0 || *value > 1.0) {
        ctx.error(node, std::string(what) + " must lie in [0, 1]" + got);
        return std::nullopt;
      }
      break;
  }
  return value;
}

std::optional<std::uint64_t> readUnsigned(Context& ctx, const YAML::Node& node,
                                          std::string_view what) {
  if (isPlainScalar(node)) {
    std::string_view text = node.Scalar();
    if (!text.empty() && text.front() == '+') text.remove_prefix(1);
    std::uint64_t value = 0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (!text.empty() && ec == std::errc{} && end == text.data() + text.size()) return value;
  }
  ctx.error(node, std::string(what) + " must be a whole number >= 0, got " + describeKind(node));
  return std::nullopt;
}

std::optional<bool> readBool(Context& ctx, const YAML::Node& node, std::string_view what) {
  // YAML 1.2's booleans only: yes/no/on/off are YAML 1.1 surprises (Norway problem).
  if (isPlainScalar(node) || (node.IsScalar() && node.Tag() == "tag:yaml.org,2002:bool")) {
    const std::string& s = node.Scalar();
    if (s == "true" || s == "True" || s == "TRUE") return true;
    if (s == "false" || s == "False" || s == "FALSE") return false;
  }
  ctx.error(node, std::string(what) + " must be true or false, got " + describeKind(node));
  return std::nullopt;
}

std::optional<std::string> readString(Context& ctx, const YAML::Node& node,
                                      std::string_view what) {
  if (node.IsScalar() && !node.Scalar().empty()) return node.Scalar();
  ctx.error(node, std::string(what) + " must be a non-empty text, got " + describeKind(node));
  return std::nullopt;
}

std::optional<std::string> readIdentifier(Context& ctx, const YAML::Node& node,
                                          std::string_view what) {
  auto text = readString(ctx, node, what);
  if (!text) return std::nullopt;
  if (!isIdentifier(*text)) {
    ctx.error(node, std::string(what) + " '" + *text +
                        "' may hold only letters, digits, '_', '-' and '.' (at most 128)");
    return std::nullopt;
  }
  return text;
}

/// One of `choices`, reported with the list when it is none of them.
std::optional<std::string> readChoice(Context& ctx, const YAML::Node& node, std::string_view what,
                                      const std::vector<std::string_view>& choices) {
  if (node.IsScalar()) {
    const std::string& s = node.Scalar();
    if (std::find(choices.begin(), choices.end(), s) != choices.end()) return s;
    ctx.error(node, std::string(what) + ": unknown value '" + s + "'" + suggestion(s, choices) +
                        "; expected one of: " + joined(choices));
    return std::nullopt;
  }
  ctx.error(node, std::string(what) + " must be one of " + joined(choices) + ", got " +
                      describeKind(node));
  return std::nullopt;
}

/// A list of exactly `n` numbers, each in `range`.
std::optional<std::vector<double>> readNumbers(Context& ctx, const YAML::Node& node,
                                               std::string_view what, std::size_t n,
                                               Range range = Range::kAny) {
  if (!node.IsSequence()) {
    ctx.error(node, std::string(what) + " must be a list of " + std::to_string(n) +
                        " numbers, got " + describeKind(node));
    return std::nullopt;
  }
  if (node.size() != n) {
    ctx.error(node, std::string(what) + " must have " + std::to_string(n) + " numbers, got " +
                        std::to_string(node.size()));
    return std::nullopt;
  }
  std::vector<double> values;
  bool ok = true;
  for (std::size_t i = 0; i < n; ++i) {
    const auto v = readNumber(ctx, node[i], std::string(what) + "[" + std::to_string(i) + "]", range);
    if (v) {
      values.push_back(*v);
    } else {
      ok = false;
    }
  }
  if (!ok) return std::nullopt;
  return values;
}

template <std::size_t N>
std::optional<std::array<double, N>> readArray(Context& ctx, const YAML::Node& node,
                                               std::string_view what, Range range = Range::kAny) {
  const auto values = readNumbers(ctx, node, what, N, range);
  if (!values) return std::nullopt;
  std::array<double, N> out{};
  std::copy(values->begin(), values->end(), out.begin());
  return out;
}

/// Reads an optional key into `out`; absent keeps `out`'s value.
void optionalNumber(Context& ctx, const MapReader& map, std::string_view key, Range range,
                    double& out, std::string_view unit = {}) {
  if (const auto node = map.get(key)) {
    if (const auto v = readNumber(ctx, *node, map.what() + ": " + std::string(key), range, unit)) {
      out = *v;
    }
  }
}

void optionalNumber(Context& ctx, const MapReader& map, std::string_view key, Range range,
                    std::optional<double>& out, std::string_view unit = {}) {
  if (const auto node = map.get(key)) {
    out = readNumber(ctx, *node, map.what() + ": " + std::string(key), range, unit);
  }
}

/// A required number; nothing (and an error) when it is missing or bad.
std::optional<double> requiredNumber(Context& ctx, const MapReader& map, std::string_view key,
                                     Range range, std::string_view unit = {}) {
  const auto node = map.required(key);
  if (!node) return std::nullopt;
  return readNumber(ctx, *node, map.what() + ": " + std::string(key), range, unit);
}

std::string keyWhat(const MapReader& map, std::string_view key) {
  return map.what() + ": " + std::string(key);
}

// ---------------------------------------------------------------------------------------------
// The parser proper

class ScenarioParser {
 public:
  ScenarioParser(Context& ctx, Scenario& scenario) : ctx_(ctx), s_(scenario) {}

  void parse(const YAML::Node& root) {
    MapReader top(ctx_, root, "scenario file");
    if (!top.valid()) return;
    top.allowOnly({"scenario", "description", "duration", "seed", "world", "stations", "link",
                   "controllers", "operator", "events", "criteria"});

    if (const auto node = top.required("scenario")) {
      if (auto name = readString(ctx_, *node, "scenario (the name)")) s_.name = *name;
    }
    if (const auto node = top.get("description")) {
      if (auto text = readString(ctx_, *node, "description")) s_.description = *text;
    }
    if (const auto d = requiredNumber(ctx_, top, "duration", Range::kPositive, "s")) {
      s_.duration = *d;
      duration_known_ = true;
    }
    if (const auto node = top.get("seed")) {
      if (const auto seed = readUnsigned(ctx_, *node, "seed")) s_.seed = *seed;
    }
    if (const auto node = top.required("world")) {
      if (auto path = readFixture(*node, "world file")) s_.world = *path;
    }
    if (const auto node = top.get("stations")) parseStations(*node);
    signals_ = listSignals(s_.stations);
    if (const auto node = top.get("link")) parseLink(*node);
    if (const auto node = top.get("controllers")) parseControllers(*node);
    if (const auto node = top.get("operator")) parseOperator(*node);
    if (const auto node = top.get("events")) parseEvents(*node);
    if (const auto node = top.required("criteria")) parseCriteria(*node);
  }

 private:
  // --- fixtures -------------------------------------------------------------------------------

  std::optional<fs::path> readFixture(const YAML::Node& node, std::string_view what) {
    const auto written = readString(ctx_, node, what);
    if (!written) return std::nullopt;
    if (!ctx_.options().check_fixtures) return fs::path(*written);
    if (auto resolved = resolveFixture(*written, ctx_.file())) return resolved;
    const fs::path folder = ctx_.file().parent_path();
    std::string where = "looked beside the scenario";
    if (const auto root = findRepositoryRoot(folder.empty() ? fs::path(".") : folder)) {
      where += " and in the repository root " + root->string();
    } else {
      where += "; no repository root (a parent folder holding fixtures/) was found";
    }
    ctx_.error(node, std::string(what) + " '" + *written + "' not found (" + where + ")");
    return std::nullopt;
  }

  // --- times ----------------------------------------------------------------------------------

  /// A time in [0, duration].
  std::optional<double> readTime(const YAML::Node& node, std::string_view what) {
    const auto t = readNumber(ctx_, node, what, Range::kNonNegative, "s");
    if (!t) return std::nullopt;
    if (duration_known_ && *t > s_.duration) {
      ctx_.error(node, std::string(what) + " = " + formatNumber(*t) +
                           " s is after the end of the run (duration " +
                           formatNumber(s_.duration) + " s)");
      return std::nullopt;
    }
    return t;
  }

  // --- stations -------------------------------------------------------------------------------

  struct DeviceKey {
    std::string_view key;  ///< stations block key (plural)
    DeviceKind kind;
    std::vector<std::string_view> schemes;  ///< URI schemes of the real drivers
  };

  static const std::vector<DeviceKey>& deviceKeys(Station station) {
    static const std::vector<DeviceKey> kOperatorKeys{
        {"arms", DeviceKind::kArm, {"fci"}},
        {"ft", DeviceKind::kFt, {"hexe"}},
        {"gloves", DeviceKind::kGlove, {"senseglove"}}};
    static const std::vector<DeviceKey> kAvatarKeys{
        {"arms", DeviceKind::kArm, {"fci"}},
        {"ft", DeviceKind::kFt, {"hexe"}},
        {"hands", DeviceKind::kHand, {"svh", "smp+can"}}};
    return station == Station::kOperator ? kOperatorKeys : kAvatarKeys;
  }

  static std::vector<std::string_view> keysOf(const std::vector<DeviceKey>& keys) {
    std::vector<std::string_view> out;
    for (const auto& k : keys) out.push_back(k.key);
    return out;
  }

  std::optional<DeviceBinding> readBinding(const YAML::Node& node, const std::string& what,
                                           const DeviceKey& key, bool per_side) {
    if (!node.IsScalar()) {
      ctx_.error(node, what + " must be sim, none or a device URI" +
                           std::string(per_side ? "" : ", or {left: ..., right: ...}") +
                           ", got " + describeKind(node));
      return std::nullopt;
    }
    const std::string& value = node.Scalar();
    if (value == "sim") return DeviceBinding{DeviceBinding::Kind::kSim, {}};
    if (value == "none") return DeviceBinding{DeviceBinding::Kind::kNone, {}};
    const auto sep = value.find("://");
    if (sep == std::string::npos || sep == 0 || sep + 3 == value.size()) {
      ctx_.error(node, what + ": '" + value + "' is neither sim, none nor a device URI " +
                           "(scheme://address, e.g. " + std::string(key.schemes.front()) +
                           "://...)");
      return std::nullopt;
    }
    const std::string_view scheme = std::string_view(value).substr(0, sep);
    if (std::find(key.schemes.begin(), key.schemes.end(), scheme) == key.schemes.end()) {
      ctx_.error(node, what + ": no driver for URI scheme '" + std::string(scheme) + "'" +
                           suggestion(scheme, key.schemes) + " (" + std::string(key.key) +
                           " take: " + joined(key.schemes) + ")");
      return std::nullopt;
    }
    if (!per_side) {
      ctx_.error(node, what + ": a device URI names one device; give it per side, e.g. "
                              "{right: \"" + value + "\", left: sim}");
      return std::nullopt;
    }
    return DeviceBinding{DeviceBinding::Kind::kReal, value};
  }

  void parseStations(const YAML::Node& node) {
    MapReader stations(ctx_, node, "stations");
    if (!stations.valid()) return;
    stations.allowOnly({"operator", "avatar"});
    for (const Station station : kStations) {
      const auto station_node = stations.get(toString(station));
      StationDevices& devices =
          station == Station::kOperator ? s_.stations.operator_station : s_.stations.avatar;
      if (!station_node) continue;
      MapReader map(ctx_, *station_node, std::string("stations: ") + toString(station));
      if (!map.valid()) continue;
      map.allowOnly(keysOf(deviceKeys(station)));
      for (const DeviceKey& key : deviceKeys(station)) {
        const auto value = map.get(key.key);
        if (!value) continue;
        SideBindings& bindings = key.kind == DeviceKind::kArm  ? devices.arms
                                 : key.kind == DeviceKind::kFt ? devices.ft
                                 : key.kind == DeviceKind::kGlove ? devices.gloves
                                                                  : devices.hands;
        const std::string what = map.what() + ": " + std::string(key.key);
        if (value->IsMap()) {
          MapReader sides(ctx_, *value, what);
          sides.allowOnly({"left", "right"});
          for (const Side side : kSides) {
            if (const auto side_node = sides.get(toString(side))) {
              if (auto b = readBinding(*side_node, what + ": " + toString(side), key, true)) {
                bindings[static_cast<std::size_t>(side)] = *b;
              }
            }
          }
        } else if (auto b = readBinding(*value, what, key, false)) {
          bindings = {*b, *b};
        }
      }
      // The sensor and the hand sit on the arm's flange: without the arm there is nothing to
      // carry them.
      for (const Side side : kSides) {
        const auto s = static_cast<std::size_t>(side);
        if (devices.arms[s].present() || !devices.ft[s].present()) continue;
        ctx_.error(*station_node, map.what() + ": the " + toString(side) +
                                      " ft sensor needs the " + toString(side) +
                                      " arm it is mounted on (arms is none there)");
      }
    }
  }

  // --- link -----------------------------------------------------------------------------------

  void readLinkParams(const MapReader& map, LinkParams& params) {
    optionalNumber(ctx_, map, "latency", Range::kNonNegative, params.latency, "s");
    optionalNumber(ctx_, map, "jitter", Range::kNonNegative, params.jitter, "s");
    optionalNumber(ctx_, map, "loss", Range::kProbability, params.loss);
    optionalNumber(ctx_, map, "reorder", Range::kProbability, params.reorder);
  }

  void parseLink(const YAML::Node& node) {
    MapReader link(ctx_, node, "link");
    if (!link.valid()) return;
    link.allowOnly({"latency", "jitter", "loss", "reorder", "up", "down"});
    LinkParams both;
    readLinkParams(link, both);
    s_.link.up = both;
    s_.link.down = both;
    for (const auto& [key, params] : {std::pair{"up", &s_.link.up}, std::pair{"down", &s_.link.down}}) {
      if (const auto direction = link.get(key)) {
        MapReader map(ctx_, *direction, std::string("link: ") + key);
        if (!map.valid()) continue;
        map.allowOnly({"latency", "jitter", "loss", "reorder"});
        readLinkParams(map, *params);
      }
    }
  }

  // --- controllers ----------------------------------------------------------------------------

  void parseControllers(const YAML::Node& node) {
    MapReader controllers(ctx_, node, "controllers");
    if (!controllers.valid()) return;
    controllers.allowOnly({"operator", "avatar"});
    if (const auto op = controllers.get("operator")) {
      MapReader map(ctx_, *op, "controllers: operator");
      if (map.valid()) {
        map.allowOnly({"predictive_model", "limit_avoidance", "force_gain", "feedback_gain",
                       "hand_feedback"});
        OperatorControllerOptions& o = s_.controllers.operator_arm;
        if (const auto v = map.get("predictive_model")) {
          o.predictive_model = readBool(ctx_, *v, keyWhat(map, "predictive_model"));
        }
        if (const auto v = map.get("limit_avoidance")) {
          o.limit_avoidance = readBool(ctx_, *v, keyWhat(map, "limit_avoidance"));
        }
        optionalNumber(ctx_, map, "force_gain", Range::kNonNegative, o.force_gain);
        optionalNumber(ctx_, map, "feedback_gain", Range::kNonNegative, o.feedback_gain);
        if (const auto v = map.get("hand_feedback")) {
          o.hand_feedback = readBool(ctx_, *v, keyWhat(map, "hand_feedback"));
        }
      }
    }
    if (const auto av = controllers.get("avatar")) {
      MapReader map(ctx_, *av, "controllers: avatar");
      if (map.valid()) {
        map.allowOnly({"stiffness", "damping", "init_duration", "stale_timeout", "recovery_delay",
                       "recovery_retry"});
        AvatarControllerOptions& a = s_.controllers.avatar_arm;
        if (const auto v = map.get("stiffness")) {
          a.stiffness = readArray<6>(ctx_, *v, keyWhat(map, "stiffness"), Range::kNonNegative);
        }
        if (const auto v = map.get("damping")) {
          a.damping = readArray<6>(ctx_, *v, keyWhat(map, "damping"), Range::kNonNegative);
        }
        optionalNumber(ctx_, map, "init_duration", Range::kNonNegative, a.init_duration, "s");
        optionalNumber(ctx_, map, "stale_timeout", Range::kPositive, a.stale_timeout, "s");
        optionalNumber(ctx_, map, "recovery_delay", Range::kNonNegative, a.recovery_delay, "s");
        optionalNumber(ctx_, map, "recovery_retry", Range::kPositive, a.recovery_retry, "s");
      }
    }
  }

  // --- the modelled human ---------------------------------------------------------------------

  void parseOperator(const YAML::Node& node) {
    MapReader op(ctx_, node, "operator");
    if (!op.valid()) return;
    op.allowOnly({"left", "right"});
    for (const Side side : kSides) {
      if (const auto side_node = op.get(toString(side))) {
        parseOperatorSide(*side_node, side, s_.operator_script.sides[static_cast<std::size_t>(side)]);
      }
    }
  }

  void parseOperatorSide(const YAML::Node& node, Side side, OperatorSide& out) {
    MapReader map(ctx_, node, std::string("operator: ") + toString(side));
    if (!map.valid()) return;
    out.scripted = true;
    map.allowOnly({"hand", "fingers", "motion", "stiffness", "damping", "rotational_stiffness",
                   "rotational_damping"});
    if (const auto motion = map.get("motion")) {
      for (const char* exclusive : {"hand", "fingers"}) {
        if (const auto key = map.keyNode(exclusive)) {
          ctx_.error(*key, map.what() + ": " + exclusive +
                               " cannot be combined with motion (the recording gives the hand "
                               "pose and the fingers)");
        }
      }
      if (auto path = readFixture(*motion, map.what() + ": motion file")) out.motion = *path;
    }
    optionalNumber(ctx_, map, "stiffness", Range::kPositive, out.stiffness, "N/m");
    optionalNumber(ctx_, map, "damping", Range::kNonNegative, out.damping, "N s/m");
    optionalNumber(ctx_, map, "rotational_stiffness", Range::kPositive, out.rotational_stiffness,
                   "Nm/rad");
    optionalNumber(ctx_, map, "rotational_damping", Range::kNonNegative, out.rotational_damping,
                   "Nm s/rad");
    if (const auto hand = map.get("hand")) parseHandKeyframes(*hand, map.what() + ": hand", out.hand);
    if (const auto fingers = map.get("fingers")) {
      parseFingerKeyframes(*fingers, map.what() + ": fingers", out.fingers);
    }
  }

  /// A list of keyframe mappings; calls `each` with each keyframe's reader and its time.
  template <class Each>
  void forEachKeyframe(const YAML::Node& node, const std::string& what, Each each) {
    if (!node.IsSequence()) {
      ctx_.error(node, what + " must be a list of keyframes ({t: ..., ...}), got " +
                           describeKind(node));
      return;
    }
    std::optional<double> previous_t;
    for (std::size_t i = 0; i < node.size(); ++i) {
      MapReader frame(ctx_, node[i], what + "[" + std::to_string(i) + "]");
      if (!frame.valid()) continue;
      std::optional<double> t;
      if (const auto t_node = frame.required("t")) {
        t = readNumber(ctx_, *t_node, keyWhat(frame, "t"), Range::kNonNegative, "s");
        if (t && previous_t && *t <= *previous_t) {
          ctx_.error(*t_node, keyWhat(frame, "t") + " = " + formatNumber(*t) +
                                  " s must be later than the keyframe before (t = " +
                                  formatNumber(*previous_t) + " s)");
        }
        if (t) previous_t = t;
      }
      each(frame, t.value_or(0.0));
    }
  }

  void parseHandKeyframes(const YAML::Node& node, const std::string& what,
                          std::vector<HandKeyframe>& out) {
    forEachKeyframe(node, what, [&](const MapReader& frame, double t) {
      frame.allowOnly({"t", "pose", "xyz", "rpy", "offset"});
      HandKeyframe key;
      key.t = t;
      key.where = locationOf(frame.node().Mark());
      const bool has_pose = frame.has("pose");
      const bool has_xyz = frame.has("xyz") || frame.has("rpy");
      const bool has_offset = frame.has("offset");
      const int forms = int{has_pose} + int{has_xyz} + int{has_offset};
      if (forms != 1) {
        ctx_.error(frame.node(), frame.what() + ": give exactly one target: pose: start, "
                                                "xyz with rpy, or offset");
        return;
      }
      if (has_pose) {
        const auto pose = frame.get("pose");
        if (pose && readChoice(ctx_, *pose, keyWhat(frame, "pose"), {"start"})) {
          key.kind = HandKeyframe::Kind::kStart;
          out.push_back(key);
        }
      } else if (has_offset) {
        const auto offset = frame.get("offset");
        if (!offset) return;
        if (const auto v = readArray<3>(ctx_, *offset, keyWhat(frame, "offset"))) {
          key.kind = HandKeyframe::Kind::kOffset;
          key.xyz = *v;
          out.push_back(key);
        }
      } else {
        const auto xyz = frame.required("xyz");
        const auto rpy = frame.required("rpy");
        std::optional<Vec3> p;
        std::optional<Vec3> r;
        if (xyz) p = readArray<3>(ctx_, *xyz, keyWhat(frame, "xyz"));
        if (rpy) r = readArray<3>(ctx_, *rpy, keyWhat(frame, "rpy"));
        if (p && r) {
          key.kind = HandKeyframe::Kind::kAbsolute;
          key.xyz = *p;
          key.rpy = *r;
          out.push_back(key);
        }
      }
    });
  }

  void parseFingerKeyframes(const YAML::Node& node, const std::string& what,
                            std::vector<FingerKeyframe>& out) {
    forEachKeyframe(node, what, [&](const MapReader& frame, double t) {
      frame.allowOnly({"t", "flexion"});
      const auto flexion = frame.required("flexion");
      if (!flexion) return;
      FingerKeyframe key;
      key.t = t;
      key.where = locationOf(frame.node().Mark());
      const std::string flexion_what = keyWhat(frame, "flexion");
      if (flexion->IsSequence()) {
        const auto v = readArray<5>(ctx_, *flexion, flexion_what, Range::kUnit);
        if (!v) return;
        key.flexion = *v;
      } else if (flexion->IsScalar()) {
        const auto v = readNumber(ctx_, *flexion, flexion_what, Range::kUnit);
        if (!v) return;
        key.flexion.fill(*v);
      } else {
        ctx_.error(*flexion, flexion_what + " must be one number for all fingers or 5 (thumb .. "
                                            "pinky), got " + describeKind(*flexion));
        return;
      }
      out.push_back(key);
    });
  }

  // --- references -----------------------------------------------------------------------------

  static std::optional<Station> stationOf(std::string_view s) {
    if (s == "operator") return Station::kOperator;
    if (s == "avatar") return Station::kAvatar;
    return std::nullopt;
  }
  static std::optional<Side> sideOf(std::string_view s) {
    if (s == "left") return Side::kLeft;
    if (s == "right") return Side::kRight;
    return std::nullopt;
  }

  /// `<station>/<side>` (or `all` when allowed), naming an arm the stations have.
  std::optional<ArmRef> readArm(const YAML::Node& node, const std::string& what, bool allow_all,
                                std::optional<Station> only = std::nullopt) {
    const auto text = readString(ctx_, node, what);
    if (!text) return std::nullopt;
    if (*text == "all") {
      if (allow_all) return ArmRef{true, Station::kAvatar, Side::kRight};
      ctx_.error(node, what + ": 'all' is not allowed here; name one arm (e.g. avatar/right)");
      return std::nullopt;
    }
    const auto slash = text->find('/');
    const auto station = slash == std::string::npos ? std::nullopt : stationOf(text->substr(0, slash));
    const auto side = slash == std::string::npos ? std::nullopt : sideOf(text->substr(slash + 1));
    if (!station || !side) {
      ctx_.error(node, what + ": '" + *text + "' is not an arm; write <station>/<side>, e.g. " +
                           "avatar/right or operator/left" + (allow_all ? ", or all" : ""));
      return std::nullopt;
    }
    if (only && *station != *only) {
      ctx_.error(node, what + ": must be an " + toString(*only) + " arm (" + toString(*only) +
                           "/left or " + toString(*only) + "/right), got '" + *text + "'");
      return std::nullopt;
    }
    if (!s_.stations.binding(*station, *side, DeviceKind::kArm).present()) {
      ctx_.error(node, what + ": the " + *text + " arm is none in stations");
      return std::nullopt;
    }
    return ArmRef{false, *station, *side};
  }

  /// `<station>/<side>/<device>`, with the device one of `kinds` and present in the stations.
  std::optional<DeviceRef> readDevice(const YAML::Node& node, const std::string& what,
                                      const std::vector<std::string_view>& kinds) {
    const auto text = readString(ctx_, node, what);
    if (!text) return std::nullopt;
    const auto first = text->find('/');
    const auto second = first == std::string::npos ? std::string::npos : text->find('/', first + 1);
    const bool three_parts = second != std::string::npos && text->find('/', second + 1) == std::string::npos;
    std::optional<Station> station;
    std::optional<Side> side;
    std::string device;
    if (three_parts) {
      station = stationOf(text->substr(0, first));
      side = sideOf(text->substr(first + 1, second - first - 1));
      device = text->substr(second + 1);
    }
    if (!station || !side) {
      ctx_.error(node, what + ": '" + *text + "' is not a device; write " +
                           "<station>/<side>/<device>, e.g. avatar/right/" +
                           std::string(kinds.front()));
      return std::nullopt;
    }
    if (std::find(kinds.begin(), kinds.end(), device) == kinds.end()) {
      ctx_.error(node, what + ": device '" + device + "' does not fit here (" + joined(kinds) + ")");
      return std::nullopt;
    }
    DeviceKind kind = DeviceKind::kArm;
    if (device == "ft") kind = DeviceKind::kFt;
    if (device == "glove") kind = DeviceKind::kGlove;
    if (device == "hand") kind = DeviceKind::kHand;
    if ((kind == DeviceKind::kGlove && *station != Station::kOperator) ||
        (kind == DeviceKind::kHand && *station != Station::kAvatar)) {
      ctx_.error(node, what + ": the " + toString(*station) + " has no " + device +
                           " (gloves are on the operator, hands on the avatar)");
      return std::nullopt;
    }
    if (!s_.stations.binding(*station, *side, kind).present()) {
      ctx_.error(node, what + ": " + *text + " is none in stations");
      return std::nullopt;
    }
    return DeviceRef{*station, *side, kind};
  }

  std::optional<Side> readSide(const YAML::Node& node, const std::string& what) {
    const auto choice = readChoice(ctx_, node, what, {"left", "right"});
    if (!choice) return std::nullopt;
    return sideOf(*choice);
  }

  /// A body a force can act on: `<station>/<side>/<link>` or the name of an object.
  std::optional<std::string> readBody(const YAML::Node& node, const std::string& what) {
    const auto text = readString(ctx_, node, what);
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
    ctx_.error(node, what + ": '" + *text + "' is not a body; write <station>/<side>/<link> " +
                         "(e.g. avatar/right/palm) or an object's name");
    return std::nullopt;
  }

  const SignalInfo* findSignal(std::string_view name) const {
    for (const SignalInfo& info : signals_) {
      if (info.name == name) return &info;
    }
    return nullptr;
  }

  /// A signal this scenario records.
  const SignalInfo* readSignal(const YAML::Node& node, const std::string& what) {
    const auto text = readString(ctx_, node, what);
    if (!text) return nullptr;
    if (const auto problem = signalNameError(*text)) {
      ctx_.error(node, what + ": '" + *text + "': " + *problem);
      return nullptr;
    }
    const SignalInfo* info = findSignal(*text);
    if (info == nullptr) {
      ctx_.error(node, what + ": '" + *text + "' is not recorded in this scenario (its device " +
                           "is none in stations, or not on that station; `hil signals` lists "
                           "the signals)");
    }
    return info;
  }

  /// `component`: an index into the signal, or norm, max, min. Required for a vector signal.
  std::optional<SignalCondition::Component> readComponent(const MapReader& map,
                                                          const SignalInfo& signal) {
    using Kind = SignalCondition::Component::Kind;
    const auto node = map.get("component");
    if (!node) {
      if (signal.size == 1) return SignalCondition::Component{Kind::kIndex, 0};
      ctx_.error(map.node(), map.what() + ": " + signal.name + " has " +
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
        ctx_.error(*node, what + ": index " + s + " is out of range; " + signal.name + " has " +
                              std::to_string(signal.size) + " values (0 .. " +
                              std::to_string(signal.size - 1) + ")");
        return std::nullopt;
      }
    }
    ctx_.error(*node, what + " must be an index (0, 1, ...), norm, max or min, got " +
                          describeKind(*node));
    return std::nullopt;
  }

  // --- events ---------------------------------------------------------------------------------

  static const std::vector<std::string_view>& actionNames() {
    static const std::vector<std::string_view> kNames{
        "push", "spawn", "move", "link_outage", "link", "sensor_fault", "device_fault",
        "user_stop", "user_release", "collision_thresholds", "controller_stall", "mark"};
    return kNames;
  }

  static std::vector<std::string_view> actionKeys(std::string_view action) {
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

  void parseEvents(const YAML::Node& node) {
    if (!node.IsSequence()) {
      ctx_.error(node, "events must be a list, got " + describeKind(node));
      return;
    }
    std::map<std::string, int> first_line;
    for (std::size_t i = 0; i < node.size(); ++i) {
      MapReader map(ctx_, node[i], "events[" + std::to_string(i) + "]");  // renamed once the id is read
      if (!map.valid()) continue;
      Event event;
      event.where = locationOf(map.node().Mark());
      bool ok = true;
      if (const auto id_node = map.required("id")) {
        if (auto id = readIdentifier(ctx_, *id_node, map.what() + ": id")) {
          event.id = *id;
          const auto [seen, inserted] = first_line.emplace(*id, locationOf(id_node->Mark()).line);
          if (!inserted) {
            ctx_.error(*id_node, "event id '" + *id + "' is used twice (first at line " +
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
      ok = parseEvent(map, event) && ok;
      // An event with errors is left out, but its id stays known so that criteria naming it
      // do not add a second, misleading error.
      if (!event.id.empty()) known_event_ids_.insert(event.id);
      if (ok) s_.events.push_back(std::move(event));
    }
  }

  bool parseEvent(const MapReader& map, Event& event) {
    const std::size_t errors_before = ctx_.errorCount();
    const auto at = map.get("at");
    const auto when = map.get("when");
    if (at && when) {
      ctx_.error(*map.keyNode("when"), map.what() + " has two triggers (at and when); give "
                                                    "exactly one");
    } else if (!at && !when) {
      ctx_.error(map.node(), map.what() + " has no trigger; give at: <time> or when: {signal, "
                                          "above|below}");
    } else if (at) {
      event.at = readTime(*at, keyWhat(map, "at"));
      if (const auto delay = map.keyNode("delay")) {
        ctx_.error(*delay, map.what() + ": delay belongs to a when trigger (with at, add it to "
                                        "the time)");
      }
    } else {
      event.when = parseCondition(*when, keyWhat(map, "when"));
      optionalNumber(ctx_, map, "delay", Range::kNonNegative, event.delay, "s");
    }
    if (const auto d = map.get("description")) {
      if (auto text = readString(ctx_, *d, keyWhat(map, "description"))) event.description = *text;
    }
    const auto action_node = map.required("action");
    std::optional<std::string> action;
    if (action_node) action = readChoice(ctx_, *action_node, keyWhat(map, "action"), actionNames());
    if (!action) {
      // Without a known action its arguments cannot be judged: only the common keys are checked.
      return false;
    }
    std::vector<std::string_view> allowed{"id", "at", "when", "delay", "action", "description"};
    for (const auto key : actionKeys(*action)) allowed.push_back(key);
    map.allowOnly(allowed);
    parseAction(map, *action, event);
    return ctx_.errorCount() == errors_before;
  }

  std::optional<SignalCondition> parseCondition(const YAML::Node& node, const std::string& what) {
    MapReader map(ctx_, node, what);
    if (!map.valid()) return std::nullopt;
    map.allowOnly({"signal", "component", "above", "below"});
    SignalCondition condition;
    const SignalInfo* signal = nullptr;
    if (const auto s = map.required("signal")) {
      signal = readSignal(*s, keyWhat(map, "signal"));
      if (signal != nullptr) condition.signal = signal->name;
    }
    std::optional<SignalCondition::Component> component;
    if (signal != nullptr) component = readComponent(map, *signal);
    const auto above = map.get("above");
    const auto below = map.get("below");
    std::optional<double> threshold;
    if (above && below) {
      ctx_.error(*map.keyNode("below"), what + ": give above or below, not both");
    } else if (!above && !below) {
      ctx_.error(map.node(), what + ": missing the threshold: above: <value> or below: <value>");
    } else {
      condition.comparison = above ? SignalCondition::Comparison::kAbove
                                   : SignalCondition::Comparison::kBelow;
      threshold = readNumber(ctx_, above ? *above : *below,
                             keyWhat(map, above ? "above" : "below"));
    }
    if (signal == nullptr || !component || !threshold) return std::nullopt;
    condition.component = *component;
    condition.threshold = *threshold;
    return condition;
  }

  LinkDirection readDirection(const MapReader& map) {
    const auto node = map.get("direction");
    if (!node) return LinkDirection::kBoth;
    const auto d = readChoice(ctx_, *node, keyWhat(map, "direction"), {"up", "down", "both"});
    if (d == "up") return LinkDirection::kUp;
    if (d == "down") return LinkDirection::kDown;
    return LinkDirection::kBoth;
  }

  void parseAction(const MapReader& map, const std::string& action, Event& event) {
    if (action == "push") {
      PushAction a;
      if (const auto n = map.required("body")) a.body = readBody(*n, keyWhat(map, "body")).value_or("");
      if (!map.has("force") && !map.has("torque")) {
        ctx_.error(map.node(), map.what() + ": a push needs force: [x, y, z] (N) and/or torque");
      }
      if (const auto n = map.get("force")) a.force = readArray<3>(ctx_, *n, keyWhat(map, "force")).value_or(Vec3{});
      if (const auto n = map.get("torque")) a.torque = readArray<3>(ctx_, *n, keyWhat(map, "torque")).value_or(Vec3{});
      a.duration = requiredNumber(ctx_, map, "duration", Range::kPositive, "s").value_or(0.0);
      event.action = a;
    } else if (action == "spawn") {
      event.action = parseSpawn(map);
    } else if (action == "move") {
      MoveAction a;
      if (const auto n = map.required("object")) a.object = readIdentifier(ctx_, *n, keyWhat(map, "object")).value_or("");
      if (const auto n = map.required("xyz")) a.xyz = readArray<3>(ctx_, *n, keyWhat(map, "xyz")).value_or(Vec3{});
      if (const auto n = map.get("rpy")) a.rpy = readArray<3>(ctx_, *n, keyWhat(map, "rpy"));
      a.duration = requiredNumber(ctx_, map, "duration", Range::kNonNegative, "s").value_or(0.0);
      event.action = a;
    } else if (action == "link_outage") {
      LinkOutageAction a;
      a.direction = readDirection(map);
      a.duration = requiredNumber(ctx_, map, "duration", Range::kPositive, "s").value_or(0.0);
      event.action = a;
    } else if (action == "link") {
      LinkChangeAction a;
      a.direction = readDirection(map);
      optionalNumber(ctx_, map, "latency", Range::kNonNegative, a.latency, "s");
      optionalNumber(ctx_, map, "jitter", Range::kNonNegative, a.jitter, "s");
      optionalNumber(ctx_, map, "loss", Range::kProbability, a.loss);
      optionalNumber(ctx_, map, "reorder", Range::kProbability, a.reorder);
      optionalNumber(ctx_, map, "duration", Range::kPositive, a.duration, "s");
      if (!map.has("latency") && !map.has("jitter") && !map.has("loss") && !map.has("reorder")) {
        ctx_.error(map.node(), map.what() + ": a link change needs at least one of latency, "
                                            "jitter, loss, reorder");
      }
      event.action = a;
    } else if (action == "sensor_fault") {
      event.action = parseSensorFault(map);
    } else if (action == "device_fault") {
      DeviceFaultAction a;
      if (const auto n = map.required("device")) {
        if (auto d = readDevice(*n, keyWhat(map, "device"), {"arm", "ft", "hand", "glove"})) a.device = *d;
      }
      if (const auto n = map.required("kind")) {
        const auto k = readChoice(ctx_, *n, keyWhat(map, "kind"), {"disconnect", "stall"});
        a.kind = k == "stall" ? DeviceFaultAction::Kind::kStall : DeviceFaultAction::Kind::kDisconnect;
      }
      optionalNumber(ctx_, map, "duration", Range::kPositive, a.duration, "s");
      event.action = a;
    } else if (action == "user_stop" || action == "user_release") {
      ArmRef arm;
      if (const auto n = map.required("arm")) arm = readArm(*n, keyWhat(map, "arm"), true).value_or(ArmRef{});
      if (action == "user_stop") {
        event.action = UserStopAction{arm};
      } else {
        event.action = UserReleaseAction{arm};
      }
    } else if (action == "collision_thresholds") {
      event.action = parseCollisionThresholds(map);
    } else if (action == "controller_stall") {
      ControllerStallAction a;
      if (const auto n = map.required("loop")) {
        if (auto d = readDevice(*n, keyWhat(map, "loop"), {"arm", "ft", "hand", "glove"})) a.loop = *d;
      }
      a.duration = requiredNumber(ctx_, map, "duration", Range::kPositive, "s").value_or(0.0);
      event.action = a;
    } else if (action == "mark") {
      MarkAction a;
      optionalNumber(ctx_, map, "duration", Range::kPositive, a.duration, "s");
      event.action = a;
    }
  }

  SpawnAction parseSpawn(const MapReader& map) {
    SpawnAction a;
    if (const auto n = map.required("object")) a.object = readIdentifier(ctx_, *n, keyWhat(map, "object")).value_or("");
    if (const auto n = map.required("xyz")) a.xyz = readArray<3>(ctx_, *n, keyWhat(map, "xyz")).value_or(Vec3{});
    if (const auto n = map.get("rpy")) a.rpy = readArray<3>(ctx_, *n, keyWhat(map, "rpy")).value_or(Vec3{});
    const auto fixture = map.get("fixture");
    const auto shape = map.get("shape");
    if (fixture && shape) {
      ctx_.error(*map.keyNode("shape"), map.what() + ": give fixture or shape, not both");
      return a;
    }
    if (fixture) {
      for (const char* key : {"size", "radius", "length", "mass", "hole"}) {
        if (const auto k = map.keyNode(key)) {
          ctx_.error(*k, map.what() + ": " + key + " describes an inline shape; the fixture " +
                             "file gives the object's geometry");
        }
      }
      if (auto path = readFixture(*fixture, keyWhat(map, "fixture"))) a.fixture = *path;
      return a;
    }
    if (!shape) {
      ctx_.error(map.node(), map.what() + ": a spawn needs fixture: <file> or shape: "
                                          "box|cylinder|sphere");
      return a;
    }
    const auto kind = readChoice(ctx_, *shape, keyWhat(map, "shape"), {"box", "cylinder", "sphere"});
    if (!kind) return a;
    ObjectShape s;
    const auto reject = [&](const char* key) {
      if (const auto k = map.keyNode(key)) {
        ctx_.error(*k, map.what() + ": " + key + " does not apply to a " + *kind);
      }
    };
    if (*kind != "box") reject("hole");
    if (*kind == "box") {
      s.kind = ObjectShape::Kind::kBox;
      if (const auto n = map.required("size")) s.size = readArray<3>(ctx_, *n, keyWhat(map, "size"), Range::kPositive).value_or(Vec3{});
      if (const auto n = map.get("hole")) {
        if (auto h = readArray<2>(ctx_, *n, keyWhat(map, "hole"), Range::kPositive)) {
          if ((*h)[0] >= s.size[0] || (*h)[1] >= s.size[1]) {
            ctx_.error(*n, keyWhat(map, "hole") + " must be smaller than the box's x and y");
          }
          s.hole = *h;
        }
      }
      reject("radius");
      reject("length");
    } else if (*kind == "cylinder") {
      s.kind = ObjectShape::Kind::kCylinder;
      s.radius = requiredNumber(ctx_, map, "radius", Range::kPositive, "m").value_or(0.0);
      s.length = requiredNumber(ctx_, map, "length", Range::kPositive, "m").value_or(0.0);
      reject("size");
    } else {
      s.kind = ObjectShape::Kind::kSphere;
      s.radius = requiredNumber(ctx_, map, "radius", Range::kPositive, "m").value_or(0.0);
      reject("size");
      reject("length");
    }
    optionalNumber(ctx_, map, "mass", Range::kNonNegative, a.mass, "kg");
    a.shape = s;
    return a;
  }

  SensorFaultAction parseSensorFault(const MapReader& map) {
    SensorFaultAction a;
    std::size_t components = 6;
    if (const auto n = map.required("sensor")) {
      if (auto d = readDevice(*n, keyWhat(map, "sensor"), {"ft", "arm"})) {
        a.sensor = *d;
        components = d->kind == DeviceKind::kArm ? 7 : 6;
      }
    }
    std::optional<std::string> kind;
    if (const auto n = map.required("kind")) {
      kind = readChoice(ctx_, *n, keyWhat(map, "kind"), {"bias", "noise", "dropout", "stuck", "nan"});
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
      ctx_.error(map.node(), map.what() + ": a " + *kind + " fault needs value: one number or " +
                                 std::to_string(components));
    } else if (kind && !takes_value && value) {
      ctx_.error(*map.keyNode("value"), map.what() + ": a " + *kind + " fault takes no value");
    } else if (value && kind) {
      const Range range = *kind == "noise" ? Range::kNonNegative : Range::kAny;
      const std::string what = keyWhat(map, "value");
      if (value->IsSequence()) {
        a.value = readNumbers(ctx_, *value, what, components, range).value_or(std::vector<double>{});
      } else if (const auto v = readNumber(ctx_, *value, what, range)) {
        a.value.assign(components, *v);
      }
    }
    optionalNumber(ctx_, map, "duration", Range::kPositive, a.duration, "s");
    return a;
  }

  CollisionThresholdsAction parseCollisionThresholds(const MapReader& map) {
    CollisionThresholdsAction a;
    if (const auto n = map.required("arm")) a.arm = readArm(*n, keyWhat(map, "arm"), true).value_or(ArmRef{});
    if (const auto n = map.get("force")) a.force = readArray<6>(ctx_, *n, keyWhat(map, "force"), Range::kPositive);
    if (const auto n = map.get("torque")) a.torque = readArray<7>(ctx_, *n, keyWhat(map, "torque"), Range::kPositive);
    if (const auto n = map.get("force_contact")) {
      a.force_contact = readArray<6>(ctx_, *n, keyWhat(map, "force_contact"), Range::kPositive);
    }
    if (const auto n = map.get("torque_contact")) {
      a.torque_contact = readArray<7>(ctx_, *n, keyWhat(map, "torque_contact"), Range::kPositive);
    }
    if (!map.has("force") && !map.has("torque") && !map.has("force_contact") &&
        !map.has("torque_contact")) {
      ctx_.error(map.node(), map.what() + ": give at least one of force, torque, force_contact, "
                                          "torque_contact");
    }
    // A contact threshold above the reflex one would never report contact before the stop.
    const auto check_order = [&](const auto& contact, const auto& reflex, const char* key) {
      if (!contact || !reflex) return;
      for (std::size_t i = 0; i < contact->size(); ++i) {
        if ((*contact)[i] > (*reflex)[i]) {
          ctx_.error(*map.get(key), map.what() + ": " + key + "[" + std::to_string(i) + "] = " +
                                        formatNumber((*contact)[i]) +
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

  // --- criteria -------------------------------------------------------------------------------

  static const std::vector<std::string_view>& criterionTypes() {
    static const std::vector<std::string_view> kTypes{
        "reflex", "no_reflex", "recovered", "tracking", "holds_pose", "feedback", "brake",
        "within_limits", "grasp", "object_pose", "signal"};
    return kTypes;
  }

  static std::vector<std::string_view> criterionKeys(std::string_view type) {
    if (type == "reflex" || type == "recovered") return {"arm", "after", "within"};
    if (type == "no_reflex" || type == "within_limits") return {"arm", "during"};
    if (type == "tracking") return {"arm", "max_error", "max_angle", "during"};
    if (type == "holds_pose") return {"arm", "during", "max_drift"};
    if (type == "feedback") return {"side", "min_force", "after", "within"};
    if (type == "brake") return {"side", "finger", "engaged", "after", "within"};
    if (type == "grasp") return {"object", "hand", "during"};
    if (type == "object_pose") return {"object", "xyz", "tolerance", "at"};
    if (type == "signal") return {"signal", "component", "min", "max", "reaches", "during"};
    return {};
  }

  /// An event id that exists (events are parsed before criteria).
  std::string readEventRef(const YAML::Node& node, const std::string& what) {
    const auto id = readString(ctx_, node, what);
    if (!id) return {};
    if (known_event_ids_.count(*id) == 0) {
      std::vector<std::string_view> ids(known_event_ids_.begin(), known_event_ids_.end());
      ctx_.error(node, what + ": no event has the id '" + *id + "'" + suggestion(*id, ids) +
                           (ids.empty() ? " (the scenario has no events)"
                                        : "; events: " + joined(ids)));
    }
    return *id;
  }

  Window readWindow(const MapReader& map, bool required) {
    Window w;
    const auto node = required ? map.required("during") : map.get("during");
    if (!node) return w;
    const std::string what = keyWhat(map, "during");
    if (node->IsSequence()) {
      const auto times = readNumbers(ctx_, *node, what, 2, Range::kNonNegative);
      if (!times) return w;
      w.kind = Window::Kind::kTimes;
      w.t0 = (*times)[0];
      w.t1 = (*times)[1];
      if (w.t0 >= w.t1) {
        ctx_.error(*node, what + ": the window [" + formatNumber(w.t0) + ", " + formatNumber(w.t1) +
                              "] must end after it starts");
      } else if (duration_known_ && w.t1 > s_.duration) {
        ctx_.error((*node)[1], what + ": the window ends at " + formatNumber(w.t1) +
                                   " s, after the end of the run (duration " +
                                   formatNumber(s_.duration) + " s)");
      }
      return w;
    }
    if (node->IsScalar()) {
      w.kind = Window::Kind::kEvent;
      w.event = readEventRef(*node, what);
      return w;
    }
    ctx_.error(*node, what + " must be [t0, t1] (s) or an event id, got " + describeKind(*node));
    return w;
  }

  void parseCriteria(const YAML::Node& node) {
    if (!node.IsSequence()) {
      ctx_.error(node, "criteria must be a list, got " + describeKind(node));
      return;
    }
    if (node.size() == 0) {
      ctx_.error(node, "criteria is empty; a scenario must check at least one thing");
      return;
    }
    std::map<std::string, int> first_line;
    for (std::size_t i = 0; i < node.size(); ++i) {
      MapReader map(ctx_, node[i], "criteria[" + std::to_string(i) + "]");
      if (!map.valid()) continue;
      const std::size_t errors_before = ctx_.errorCount();
      Criterion criterion;
      criterion.where = locationOf(map.node().Mark());
      std::optional<std::string> type;
      if (const auto t = map.required("type")) {
        type = readChoice(ctx_, *t, keyWhat(map, "type"), criterionTypes());
      }
      YAML::Node id_at = map.node();
      if (const auto id_node = map.get("id")) {
        id_at = *id_node;
        criterion.id = readIdentifier(ctx_, *id_node, keyWhat(map, "id")).value_or("");
      } else if (type) {
        criterion.id = *type + "-" + std::to_string(i + 1);
      }
      if (!criterion.id.empty()) {
        const auto [seen, inserted] = first_line.emplace(criterion.id, locationOf(id_at.Mark()).line);
        if (!inserted) {
          ctx_.error(id_at, "criterion id '" + criterion.id + "' is used twice (first at line " +
                                std::to_string(seen->second) + ")");
        }
      }
      if (const auto d = map.get("description")) {
        criterion.description = readString(ctx_, *d, keyWhat(map, "description")).value_or("");
      }
      if (!type) continue;
      if (!criterion.id.empty()) map.setWhat("criterion '" + criterion.id + "'");
      std::vector<std::string_view> allowed{"id", "type", "description"};
      for (const auto key : criterionKeys(*type)) allowed.push_back(key);
      map.allowOnly(allowed);
      criterion.spec = parseCriterion(map, *type);
      if (ctx_.errorCount() == errors_before) s_.criteria.push_back(std::move(criterion));
    }
  }

  CriterionSpec parseCriterion(const MapReader& m, const std::string& type) {
    const auto arm = [&](bool allow_all, std::optional<Station> only = std::nullopt) {
      const auto n = m.required("arm");
      if (!n) return ArmRef{};
      return readArm(*n, keyWhat(m, "arm"), allow_all, only).value_or(ArmRef{});
    };
    const auto after = [&] {
      const auto n = m.required("after");
      return n ? readEventRef(*n, keyWhat(m, "after")) : std::string{};
    };
    const auto positive = [&](std::string_view key, std::string_view unit) {
      return requiredNumber(ctx_, m, key, Range::kPositive, unit).value_or(0.0);
    };
    const auto side = [&](const char* key) {
      const auto n = m.required(key);
      if (!n) return Side::kRight;
      return readSide(*n, keyWhat(m, key)).value_or(Side::kRight);
    };
    const auto object = [&] {
      const auto n = m.required("object");
      return n ? readIdentifier(ctx_, *n, keyWhat(m, "object")).value_or("") : std::string{};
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
    if (type == "no_reflex") return NoReflexCriterion{arm(true), readWindow(m, false)};
    if (type == "within_limits") return WithinLimitsCriterion{arm(true), readWindow(m, false)};
    if (type == "tracking") {
      TrackingCriterion c;
      c.arm = arm(false, Station::kAvatar);
      c.max_error = positive("max_error", "m");
      optionalNumber(ctx_, m, "max_angle", Range::kPositive, c.max_angle, "rad");
      c.during = readWindow(m, false);
      return c;
    }
    if (type == "holds_pose") {
      HoldsPoseCriterion c;
      c.arm = arm(false);
      c.during = readWindow(m, true);
      c.max_drift = positive("max_drift", "m");
      return c;
    }
    if (type == "feedback") {
      FeedbackCriterion c;
      c.side = side("side");
      const YAML::Node side_node = m.get("side").value_or(m.node());
      if (!s_.stations.binding(Station::kOperator, c.side, DeviceKind::kArm).present()) {
        ctx_.error(side_node, m.what() + ": the operator's " + toString(c.side) +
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
      if (!s_.stations.binding(Station::kOperator, c.side, DeviceKind::kGlove).present()) {
        ctx_.error(m.get("side").value_or(m.node()),
                   m.what() + ": the operator's " + toString(c.side) + " glove is none in stations");
      }
      if (const auto n = m.required("finger")) {
        const auto f = readChoice(ctx_, *n, keyWhat(m, "finger"),
                                  {"thumb", "index", "middle", "ring", "pinky", "all"});
        const std::vector<std::string_view> order{"thumb", "index", "middle", "ring", "pinky"};
        if (f && *f != "all") {
          c.finger = static_cast<std::size_t>(std::find(order.begin(), order.end(), *f) - order.begin());
        }
      }
      if (const auto n = m.required("engaged")) c.engaged = readBool(ctx_, *n, keyWhat(m, "engaged")).value_or(true);
      c.after = after();
      c.within = positive("within", "s");
      return c;
    }
    if (type == "grasp") {
      GraspCriterion c;
      c.object = object();
      if (const auto n = m.required("hand")) {
        if (const auto a = readArm(*n, keyWhat(m, "hand"), false, Station::kAvatar)) c.hand = a->side;
      }
      c.during = readWindow(m, true);
      return c;
    }
    if (type == "object_pose") {
      ObjectPoseCriterion c;
      c.object = object();
      if (const auto n = m.required("xyz")) c.xyz = readArray<3>(ctx_, *n, keyWhat(m, "xyz")).value_or(Vec3{});
      c.tolerance = positive("tolerance", "m");
      if (const auto n = m.required("at")) c.at = readTime(*n, keyWhat(m, "at")).value_or(0.0);
      return c;
    }
    // signal
    SignalCriterion c;
    if (const auto n = m.required("signal")) {
      if (const SignalInfo* info = readSignal(*n, keyWhat(m, "signal"))) {
        c.signal = info->name;
        c.component_given = m.has("component");
        if (const auto comp = readComponent(m, *info)) c.component = *comp;
      }
    }
    optionalNumber(ctx_, m, "min", Range::kAny, c.min);
    optionalNumber(ctx_, m, "max", Range::kAny, c.max);
    optionalNumber(ctx_, m, "reaches", Range::kAny, c.reaches);
    if (!m.has("min") && !m.has("max") && !m.has("reaches")) {
      ctx_.error(m.node(), m.what() + ": give min, max and/or reaches");
    } else if (c.min && c.max && *c.min > *c.max) {
      ctx_.error(*m.get("max"), m.what() + ": max = " + formatNumber(*c.max) +
                                    " is below min = " + formatNumber(*c.min));
    }
    c.during = readWindow(m, false);
    return c;
  }

  Context& ctx_;
  Scenario& s_;
  bool duration_known_{false};
  std::vector<SignalInfo> signals_;
  std::set<std::string> known_event_ids_;
};

}  // namespace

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
  Context ctx(file.string(), file, options);
  ParseResult result;
  Scenario scenario;
  scenario.file = file;
  const std::string content(text);
  try {
    const YAML::Node root = YAML::Load(content);  // the first document only
    if (const auto trailing = afterFirstDocument(content)) {
      if (trailing->stuck) {
        ctx.error(trailing->where, "YAML syntax error: unexpected ',', ']' or '}' outside a "
                                   "list or mapping");
        result.errors = ctx.takeErrors();
        return result;
      }
      ctx.error(trailing->where, "a scenario file holds one YAML document; this is a second one");
    }
    if (root.IsNull()) {
      ctx.error(YAML::Mark(), "the file is empty; a scenario needs at least scenario, duration, "
                              "world and criteria");
    } else {
      ScenarioParser(ctx, scenario).parse(root);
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
                       {Diagnostic{file.string(), 0, 0, "cannot open the file (missing or not "
                                                        "readable)"}}};
  }
  std::ostringstream content;
  content << in.rdbuf();
  return parseScenarioText(content.str(), file, options);
}

}  // namespace hil::scenario
