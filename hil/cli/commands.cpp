#include "hil/cli/commands.hpp"

#include <algorithm>
#include <iomanip>
#include <ostream>
#include <system_error>

#include "hil/link/udp_key.hpp"
#include "hil/scenario/parser.hpp"
#include "hil/scenario/signals.hpp"

namespace hil::cli {

namespace fs = std::filesystem;
using scenario::Diagnostic;
using scenario::listSignals;
using scenario::ParseResult;
using scenario::parseScenarioFile;
using scenario::SignalInfo;

std::vector<fs::path> collectScenarioFiles(const std::vector<std::string>& paths,
                                           std::vector<std::string>& errors) {
  std::vector<fs::path> files;
  for (const std::string& path : paths) {
    std::error_code ec;
    if (fs::is_directory(path, ec)) {
      std::vector<fs::path> found;
      auto it =
          fs::recursive_directory_iterator(path, fs::directory_options::skip_permission_denied, ec);
      for (; !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
        if (it->path().extension() == ".yaml" && it->is_regular_file(ec))
          found.push_back(it->path());
      }
      if (ec) errors.push_back(path + ": cannot list the folder: " + ec.message());
      if (found.empty() && !ec)
        errors.push_back(path + ": no *.yaml scenario files in this folder");
      std::sort(found.begin(), found.end());
      files.insert(files.end(), found.begin(), found.end());
    } else if (fs::exists(path, ec)) {
      files.emplace_back(path);
    } else {
      errors.push_back(path + ": no such file or folder");
    }
  }
  return files;
}

int runCheck(const std::vector<std::string>& paths, std::ostream& out, std::ostream& err) {
  std::vector<std::string> path_errors;
  const auto files = collectScenarioFiles(paths, path_errors);
  for (const auto& e : path_errors) err << e << '\n';
  std::size_t bad_files = 0;
  std::size_t error_count = path_errors.size();
  for (const fs::path& file : files) {
    const ParseResult result = parseScenarioFile(file);
    if (result.ok()) continue;
    ++bad_files;
    error_count += result.errors.size();
    for (const Diagnostic& d : result.errors) err << d.str() << '\n';
  }
  const auto plural = [](std::size_t n, const char* word) {
    return std::to_string(n) + " " + word + (n == 1 ? "" : "s");
  };
  out << "hil check: " << plural(files.size(), "scenario file") << ", "
      << (files.size() - bad_files) << " valid";
  if (error_count > 0) {
    out << ", " << bad_files << " invalid (" << plural(error_count, "error") << ")";
  }
  out << '\n';
  return error_count == 0 ? 0 : 2;
}

int runSignals(const std::string& file, bool names_only, std::ostream& out, std::ostream& err) {
  const ParseResult result = parseScenarioFile(file);
  if (!result.ok()) {
    for (const Diagnostic& d : result.errors) err << d.str() << '\n';
    return 2;
  }
  const auto signals = listSignals(result.scenario->stations);
  if (names_only) {
    for (const SignalInfo& s : signals) out << s.name << '\n';
    return 0;
  }
  std::size_t width = 6;
  for (const SignalInfo& s : signals) width = std::max(width, s.name.size());
  out << std::left << std::setw(static_cast<int>(width)) << "signal"
      << "  " << std::setw(6) << "values"
      << "  " << std::setw(7) << "unit"
      << "  " << std::setw(7) << "rate"
      << "  meaning\n";
  for (const SignalInfo& s : signals) {
    out << std::left << std::setw(static_cast<int>(width)) << s.name << "  " << std::setw(6)
        << s.size << "  " << std::setw(7) << s.unit << "  " << std::setw(7)
        << (std::to_string(static_cast<int>(s.rate_hz)) + " Hz") << "  " << s.description << '\n';
  }
  return 0;
}

int runKeygen(const std::string& file, std::ostream& out, std::ostream& err) {
  try {
    link::writeKeyFile(file);
  } catch (const link::KeyFileError& e) {
    err << "hil keygen: " << e.what() << '\n';
    return 2;
  }
  out << "wrote a 32-byte link key to " << file << " (mode 0600); copy it to the other station "
      << "over a channel you trust\n";
  return 0;
}

}  // namespace hil::cli
