// The parser's YAML reader: diagnostics, mappings and typed values (yaml_reader.hpp).
#include "hil/scenario/yaml_reader.hpp"

#include <charconv>
#include <cmath>
#include <map>
#include <sstream>
#include <system_error>
#include <utility>

namespace hil::scenario::parsing {

namespace fs = std::filesystem;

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

namespace {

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

}  // namespace

std::string joined(const std::vector<std::string_view>& names) {
  std::string out;
  for (const auto name : names) {
    if (!out.empty()) out += ", ";
    out += name;
  }
  return out;
}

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
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
           c == '-' || c == '.';
  });
}

bool isPlainScalar(const YAML::Node& node) {
  return node.IsScalar() && (node.Tag() == "?" || node.Tag() == "tag:yaml.org,2002:float" ||
                             node.Tag() == "tag:yaml.org,2002:int");
}

Context::Context(std::string file_name, fs::path file, ParseOptions options)
    : file_name_(std::move(file_name)), file_(std::move(file)), options_(options) {}

void Context::error(const YAML::Mark& mark, std::string message) {
  const SourceLocation where = locationOf(mark);
  errors_.push_back(Diagnostic{file_name_, where.line, where.column, std::move(message)});
}

std::vector<Diagnostic> Context::takeErrors() {
  std::stable_sort(errors_.begin(), errors_.end(), [](const Diagnostic& a, const Diagnostic& b) {
    return std::pair(a.line, a.column) < std::pair(b.line, b.column);
  });
  return std::move(errors_);
}

MapReader::MapReader(Context& ctx, const YAML::Node& node, std::string what)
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

std::optional<YAML::Node> MapReader::get(std::string_view key) const {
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

std::optional<YAML::Node> MapReader::keyNode(std::string_view key) const {
  const Entry* entry = find(key);
  if (entry == nullptr) return std::nullopt;
  return entry->key;
}

std::optional<YAML::Node> MapReader::required(std::string_view key) const {
  auto value = get(key);
  if (!value && valid_ && find(key) == nullptr) {
    ctx_.error(node_, what_ + ": missing required key '" + std::string(key) + "'");
  }
  return value;
}

void MapReader::allowOnly(const std::vector<std::string_view>& allowed) const {
  for (const Entry& entry : entries_) {
    if (std::find(allowed.begin(), allowed.end(), entry.name) != allowed.end()) continue;
    ctx_.error(entry.key, what_ + ": unknown key '" + entry.name + "'" +
                              suggestion(entry.name, allowed) +
                              "; expected one of: " + joined(allowed));
  }
}

const MapReader::Entry* MapReader::find(std::string_view key) const {
  for (const Entry& entry : entries_) {
    if (entry.name == key) return &entry;
  }
  return nullptr;
}

// ---------------------------------------------------------------------------------------------
// Scalars

namespace {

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

}  // namespace

std::optional<double> readNumber(Context& ctx, const YAML::Node& node, std::string_view what) {
  if (isPlainScalar(node)) {
    if (const auto value = parseDouble(node.Scalar())) return value;
  }
  ctx.error(node, std::string(what) + " must be a number, got " + describeKind(node));
  return std::nullopt;
}

std::optional<double> readNumber(Context& ctx, const YAML::Node& node, std::string_view what,
                                 Range range, std::string_view unit) {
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

std::optional<std::string> readString(Context& ctx, const YAML::Node& node, std::string_view what) {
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

std::optional<std::vector<double>> readNumbers(Context& ctx, const YAML::Node& node,
                                               std::string_view what, std::size_t n, Range range) {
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
    const auto v =
        readNumber(ctx, node[i], std::string(what) + "[" + std::to_string(i) + "]", range);
    if (v) {
      values.push_back(*v);
    } else {
      ok = false;
    }
  }
  if (!ok) return std::nullopt;
  return values;
}

void optionalNumber(Context& ctx, const MapReader& map, std::string_view key, Range range,
                    double& out, std::string_view unit) {
  if (const auto node = map.get(key)) {
    if (const auto v = readNumber(ctx, *node, map.what() + ": " + std::string(key), range, unit)) {
      out = *v;
    }
  }
}

void optionalNumber(Context& ctx, const MapReader& map, std::string_view key, Range range,
                    std::optional<double>& out, std::string_view unit) {
  if (const auto node = map.get(key)) {
    out = readNumber(ctx, *node, map.what() + ": " + std::string(key), range, unit);
  }
}

std::optional<double> requiredNumber(Context& ctx, const MapReader& map, std::string_view key,
                                     Range range, std::string_view unit) {
  const auto node = map.required(key);
  if (!node) return std::nullopt;
  return readNumber(ctx, *node, map.what() + ": " + std::string(key), range, unit);
}

std::string keyWhat(const MapReader& map, std::string_view key) {
  return map.what() + ": " + std::string(key);
}

}  // namespace hil::scenario::parsing
