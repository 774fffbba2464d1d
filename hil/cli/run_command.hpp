// `hil run` (SCENARIOS.md "The command"), kept out of main.cpp so tests can call it.
// Exit codes: 0 every criterion of every scenario passed; 1 some failed (or a run broke off);
// 2 bad input (file:line:column: message on stderr, nothing run).
#pragma once

#include <cstdint>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "hil/runtime/realtime_config.hpp"

namespace hil::cli {

struct RunCommandOptions {
  std::vector<std::string> paths;  ///< files and folders (every *.yaml below a folder)
  std::string junit;               ///< JUnit XML file to write, or empty
  std::string json;                ///< JSON file to write, or empty
  std::string record_dir;          ///< MCAP recordings, one per scenario, or empty
  double scene_rate_hz{50.0};      ///< the recordings' scene (Foxglove 3D) [Hz]; 0: none
  std::string report_dir;          ///< HTML report: a page per scenario + index.html, or empty
  double realtime{0.0};            ///< 0 as fast as possible; else the pace factor
  unsigned jobs{1};
  std::string shard;  ///< "K/N" or empty
  std::optional<std::uint64_t> seed;
  /// `--seeds`: a seed list (batch.hpp parseSeedList), or empty. Each scenario runs once per
  /// seed. Exclusive with `seed`. Naming one seed is the same as `seed` (names unchanged);
  /// two or more make a sweep (report/sweep.hpp: names, files, grouping).
  std::optional<std::string> seeds;
  bool progress{false};  ///< progress lines on stderr (default: when stderr is a terminal)
  /// Real-device URIs of emulatable kinds run against in-process wire emulators backed by the
  /// simulated devices (engine.hpp, RunOptions::emulate).
  bool emulate{false};
  /// `--rt[=enforce]`, `--rt-priority`, `--rt-cpus` (engine.hpp, RunOptions::rt).
  runtime::RtOptions rt;
};

[[nodiscard]] int runCommand(const RunCommandOptions& options, std::ostream& out,
                             std::ostream& err);

}  // namespace hil::cli
