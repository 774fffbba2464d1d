// Reads and validates scenario files (SCENARIOS.md; keys: scenarios/README.md).
//
// Every problem becomes a Diagnostic `file:line:column: message` (1-based), and the parser goes
// on after one so that a file's errors are reported together: an unknown key does not hide a
// missing one elsewhere. Only a file that is not YAML at all stops at its first error. No input
// crashes or throws out of these functions (tests/fuzz/scenario_fuzz.cpp).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "hil/scenario/scenario.hpp"

namespace hil::scenario {

struct Diagnostic {
  std::string file;  ///< as the user named it
  int line{0};       ///< 1-based; 0 when the problem has no position (file unreadable)
  int column{0};     ///< 1-based
  std::string message;

  /// `file:line:column: message` (or `file: message` without a position).
  [[nodiscard]] std::string str() const;
};

struct ParseOptions {
  /// Look fixtures (world, motion CSV, object fixture) up on disk and report missing ones.
  /// Off for the fuzzer, which has no files; paths are then kept as written.
  bool check_fixtures{true};
};

struct ParseResult {
  std::optional<Scenario> scenario;  ///< set only when there are no errors
  std::vector<Diagnostic> errors;

  [[nodiscard]] bool ok() const noexcept { return errors.empty() && scenario.has_value(); }
};

/// Reads and validates one file.
[[nodiscard]] ParseResult parseScenarioFile(const std::filesystem::path& file,
                                            const ParseOptions& options = {});

/// Validates YAML text. `file` names it in diagnostics and anchors relative fixture paths
/// (its folder, and the repository root found from it: see findRepositoryRoot).
[[nodiscard]] ParseResult parseScenarioText(std::string_view text,
                                            const std::filesystem::path& file,
                                            const ParseOptions& options = {});

/// The repository root for fixture lookups: the nearest folder, starting at `start` and going
/// up, that holds a `fixtures/` directory. Nothing if there is none.
[[nodiscard]] std::optional<std::filesystem::path> findRepositoryRoot(
    const std::filesystem::path& start);

/// A fixture path as written resolved against the scenario's folder first, then the repository
/// root (absolute paths are taken as they are). Nothing if neither holds a regular file.
[[nodiscard]] std::optional<std::filesystem::path> resolveFixture(
    const std::filesystem::path& written, const std::filesystem::path& scenario_file);

}  // namespace hil::scenario
