// The signals a scenario records: one table (name, size, unit, rate) that the recorder, the
// criteria and `hil signals` share, so a signal name in a scenario file can be checked before
// anything runs. scenarios/README.md carries the same table for users.
#pragma once

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "hil/scenario/scenario.hpp"

namespace hil::scenario {

/// Where a quantity exists.
enum class SignalScope : unsigned {
  kOperator = 1U,  ///< operator station devices
  kAvatar = 2U,    ///< avatar devices
  kBoth = 3U,
  kSimulatedHuman = 4U,  ///< operator side whose arm is simulated (the modelled human)
  kLink = 8U,            ///< link/up and link/down
};

/// One row of the table. `device` is the third name component (`arm`, `ft`, `hand`, `glove`,
/// `human`), or the second for the link's quantities.
struct SignalSpec {
  std::string_view device;
  std::string_view quantity;
  std::size_t size;  ///< values per sample; 0 for a hand: its channel count (SVH 9, SIH 5)
  std::string_view unit;
  double rate_hz;
  SignalScope scope;
  std::string_view description;
};

/// The whole table, in the order `hil signals` prints it.
[[nodiscard]] std::span<const SignalSpec> signalTable() noexcept;

/// One recorded signal of a scenario.
struct SignalInfo {
  std::string name;  ///< e.g. "avatar/right/arm/q"
  std::size_t size{1};
  std::string unit;
  double rate_hz{0.0};
  std::string description;
};

/// The signals a scenario with these stations records, sorted by name.
[[nodiscard]] std::vector<SignalInfo> listSignals(const Stations& stations);

/// Channel count of a hand binding: SVH 9 (svh://, and the simulated right hand), SIH 5
/// (smp+can://, and the simulated left hand).
[[nodiscard]] std::size_t handChannels(const DeviceBinding& binding, Side side);

/// Checks the form `<station>/<side>/<device>/<quantity>` or `link/up|down/<quantity>` against
/// the table (not against the stations). Returns an error message, or nothing when well formed.
[[nodiscard]] std::optional<std::string> signalNameError(std::string_view name);

}  // namespace hil::scenario
