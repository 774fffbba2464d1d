// libFuzzer target over the scenario parser (from a memory buffer, no files): any input must
// come back as either a scenario or a list of positioned errors, never a crash, a hang, an
// exception or undefined behaviour. Build and run: tests/fuzz/README.md.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "hil/scenario/parser.hpp"
#include "hil/scenario/signals.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  hil::scenario::ParseOptions options;
  options.check_fixtures = false;  // fixture paths are whatever the fuzzer wrote
  const auto result = hil::scenario::parseScenarioText(text, "fuzz.yaml", options);
  // The contract of ParseResult: a scenario exactly when there are no errors, and every error
  // says something.
  if (result.ok() == !result.errors.empty()) __builtin_trap();
  for (const auto& error : result.errors) {
    if (error.message.empty() || error.line < 0 || error.column < 0) __builtin_trap();
  }
  if (result.ok()) {
    // What a valid scenario feeds on next must hold up too.
    const auto signals = hil::scenario::listSignals(result.scenario->stations);
    if (signals.empty()) __builtin_trap();
  }
  return 0;
}
