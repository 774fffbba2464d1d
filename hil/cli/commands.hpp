// `hil check`, `hil signals` and `hil keygen` (SCENARIOS.md "The command"), kept out of main.cpp
// so that tests can call them. Exit codes: 0 ok, 2 bad input.
#pragma once

#include <filesystem>
#include <iosfwd>
#include <string>
#include <vector>

namespace hil::cli {

/// The scenario files named by `paths`: files as given, folders as every `*.yaml` below them,
/// sorted. Paths that do not exist, and folders without any scenario, are reported in `errors`
/// (`path: message`).
[[nodiscard]] std::vector<std::filesystem::path> collectScenarioFiles(
    const std::vector<std::string>& paths, std::vector<std::string>& errors);

/// Validates every file: diagnostics on `err`, one summary line on `out`. 0 all good, 2 not.
[[nodiscard]] int runCheck(const std::vector<std::string>& paths, std::ostream& out,
                           std::ostream& err);

/// Lists the signals a scenario records (name, values, unit, rate, meaning), or only the names.
[[nodiscard]] int runSignals(const std::string& file, bool names_only, std::ostream& out,
                             std::ostream& err);

/// Writes a new link key file (32 random bytes, mode 0600; hil/link/udp_key.hpp). 0 written,
/// 2 refused (the file exists, or cannot be created), with the reason on `err`.
[[nodiscard]] int runKeygen(const std::string& file, std::ostream& out, std::ostream& err);

}  // namespace hil::cli
