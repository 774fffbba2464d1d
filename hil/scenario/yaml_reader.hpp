// The parser's YAML reader (private to hil/scenario): a Context collects the diagnostics of one
// file; MapReader wraps one YAML mapping (rejects duplicate and unknown keys, reports missing
// ones); the read* functions convert one value or report why they cannot, with "did you mean"
// suggestions for near misses. Nothing here knows the scenario format's sections: those are in
// parser_sections.hpp.
#pragma once

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "hil/scenario/parser.hpp"

namespace hil::scenario::parsing {

/// 1-based line and column of a yaml-cpp mark (0-based); {0, 0} for a null mark.
[[nodiscard]] SourceLocation locationOf(const YAML::Mark& mark);

/// What a node is, for "got ..." in messages: "a mapping", "a list", "'text'", "nothing".
[[nodiscard]] std::string describeKind(const YAML::Node& node);

/// A number as messages print it (an ostream's default: 6 significant digits, 0.5, 10, 1e-05).
[[nodiscard]] std::string formatNumber(double value);

/// "a, b, c".
[[nodiscard]] std::string joined(const std::vector<std::string_view>& names);

/// " (did you mean 'x'?)" for a near miss among `known`, else "".
[[nodiscard]] std::string suggestion(std::string_view word,
                                     const std::vector<std::string_view>& known);

/// Letters, digits, '_', '-' and '.', 1 to 128 of them: ids and object names.
[[nodiscard]] bool isIdentifier(std::string_view s);

/// A plain (unquoted) scalar or one explicitly tagged as a number: a quoted "5" is text.
[[nodiscard]] bool isPlainScalar(const YAML::Node& node);

/// The diagnostics of one file, and what every section needs to know about it.
class Context {
 public:
  Context(std::string file_name, std::filesystem::path file, ParseOptions options);

  void error(const YAML::Mark& mark, std::string message);
  void error(const YAML::Node& node, std::string message) {
    error(node.Mark(), std::move(message));
  }

  /// Every error so far, sorted by position (stable: one place's errors keep their order).
  [[nodiscard]] std::vector<Diagnostic> takeErrors();
  [[nodiscard]] std::size_t errorCount() const noexcept { return errors_.size(); }
  [[nodiscard]] const std::filesystem::path& file() const noexcept { return file_; }
  [[nodiscard]] const ParseOptions& options() const noexcept { return options_; }

 private:
  std::string file_name_;
  std::filesystem::path file_;
  ParseOptions options_;
  std::vector<Diagnostic> errors_;
};

/// One YAML mapping of the format. `what` names it in messages ("event 'push'").
class MapReader {
 public:
  /// Reports a node that is not a mapping, keys that are not plain names, and duplicate keys.
  MapReader(Context& ctx, const YAML::Node& node, std::string what);

  [[nodiscard]] bool valid() const noexcept { return valid_; }
  [[nodiscard]] const YAML::Node& node() const noexcept { return node_; }
  [[nodiscard]] const std::string& what() const noexcept { return what_; }
  /// Once the mapping's id is known, messages name it ("event 'push'" for "events[2]").
  void setWhat(std::string what) { what_ = std::move(what); }

  [[nodiscard]] bool has(std::string_view key) const { return find(key) != nullptr; }

  /// The key's value. `key:` with nothing after it is reported here, at the key (yaml-cpp
  /// puts an empty value's mark at the start of the next line, which would mislead).
  [[nodiscard]] std::optional<YAML::Node> get(std::string_view key) const;

  /// The key node itself: errors about the key's presence point at it.
  [[nodiscard]] std::optional<YAML::Node> keyNode(std::string_view key) const;

  /// The key's value; a missing key is reported at the mapping.
  [[nodiscard]] std::optional<YAML::Node> required(std::string_view key) const;

  /// Reports every key not in `allowed`.
  void allowOnly(const std::vector<std::string_view>& allowed) const;

 private:
  struct Entry {
    std::string name;
    YAML::Node key;
    YAML::Node value;
    mutable bool null_reported{false};
  };
  [[nodiscard]] const Entry* find(std::string_view key) const;

  Context& ctx_;
  YAML::Node node_;
  std::string what_;
  bool valid_{true};
  std::vector<Entry> entries_;
};

// ---------------------------------------------------------------------------------------------
// Typed readers: the value, or nothing and an error at the node.

enum class Range : std::uint8_t { kAny, kNonNegative, kPositive, kProbability, kUnit };

/// A finite number ("inf" and "nan" are not numbers here).
[[nodiscard]] std::optional<double> readNumber(Context& ctx, const YAML::Node& node,
                                               std::string_view what);

/// A finite number in `range`; `unit` follows the value in the message ("got -1 s").
[[nodiscard]] std::optional<double> readNumber(Context& ctx, const YAML::Node& node,
                                               std::string_view what, Range range,
                                               std::string_view unit = {});

[[nodiscard]] std::optional<std::uint64_t> readUnsigned(Context& ctx, const YAML::Node& node,
                                                        std::string_view what);

/// true or false (also True, TRUE, ...), never YAML 1.1's yes/no/on/off.
[[nodiscard]] std::optional<bool> readBool(Context& ctx, const YAML::Node& node,
                                           std::string_view what);

[[nodiscard]] std::optional<std::string> readString(Context& ctx, const YAML::Node& node,
                                                    std::string_view what);

/// A non-empty text that isIdentifier.
[[nodiscard]] std::optional<std::string> readIdentifier(Context& ctx, const YAML::Node& node,
                                                        std::string_view what);

/// One of `choices`, reported with the list when it is none of them.
[[nodiscard]] std::optional<std::string> readChoice(Context& ctx, const YAML::Node& node,
                                                    std::string_view what,
                                                    const std::vector<std::string_view>& choices);

/// A list of exactly `n` numbers, each in `range`.
[[nodiscard]] std::optional<std::vector<double>> readNumbers(Context& ctx, const YAML::Node& node,
                                                             std::string_view what, std::size_t n,
                                                             Range range = Range::kAny);

template <std::size_t N>
[[nodiscard]] std::optional<std::array<double, N>> readArray(Context& ctx, const YAML::Node& node,
                                                             std::string_view what,
                                                             Range range = Range::kAny) {
  const auto values = readNumbers(ctx, node, what, N, range);
  if (!values) return std::nullopt;
  std::array<double, N> out{};
  std::copy(values->begin(), values->end(), out.begin());
  return out;
}

/// Reads an optional key into `out`; absent keeps `out`'s value.
void optionalNumber(Context& ctx, const MapReader& map, std::string_view key, Range range,
                    double& out, std::string_view unit = {});

void optionalNumber(Context& ctx, const MapReader& map, std::string_view key, Range range,
                    std::optional<double>& out, std::string_view unit = {});

/// A required number; nothing (and an error) when it is missing or bad.
[[nodiscard]] std::optional<double> requiredNumber(Context& ctx, const MapReader& map,
                                                   std::string_view key, Range range,
                                                   std::string_view unit = {});

/// "<map's what>: <key>", how a value's messages name it.
[[nodiscard]] std::string keyWhat(const MapReader& map, std::string_view key);

}  // namespace hil::scenario::parsing
