// The device registry: one entry per URI scheme, the only place that knows which schemes exist.
//
// Everything that meets a device URI asks it: the scenario parser (which kinds a scheme is, so a
// hand URI under `arms:` is refused), the signal table (a hand's channel count), the engine
// (build the real driver, or with --emulate the real driver against an emulator backed by a
// simulated twin), `hil bench` (the bench routine), `hil emulate` (the standalone emulator)
// and the command line's help. None of them
// names a scheme. Adding a device is a driver folder under drivers/ plus one entry in
// registry.cpp (README, "Adding a device").
//
// `sim` and `none` are not schemes: a simulated device is the world's own and is built by the
// engine from the world file.
#pragma once

#include <cstddef>
#include <cstdint>
#include <iosfwd>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "drivers/arm.hpp"
#include "drivers/device.hpp"
#include "drivers/ft_sensor.hpp"
#include "drivers/glove.hpp"
#include "drivers/hand.hpp"
#include "drivers/sim/sim_arm.hpp"
#include "drivers/sim/sim_ft_sensor.hpp"
#include "drivers/sim/sim_glove.hpp"
#include "drivers/sim/sim_hand.hpp"
#include "hil/devices/device_kind.hpp"

namespace hil::bench {
struct BenchOptions;
}

namespace hil::sim {
class World;
}

namespace hil::devices {

class EmulatorSet;
class EmulatorHandle;

/// A factory's refusal: DeviceContext::what, then why. Off the loop only.
class DeviceError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// What a factory is given to build one device of a bench.
struct DeviceContext {
  std::string name;  ///< the device's name, "avatar/right/ft"
  std::string uri;   ///< as the scenario wrote it
  std::string what;  ///< message prefix naming the file, the device and the URI
  bool open{true};   ///< false (hil check): build nothing that opens a port or starts a thread
  // --emulate only: the world the twin lives in, the bench's emulators, and the simulated
  // device this slot would have with `sim` (the twin starts from its configuration).
  sim::World* world{nullptr};
  EmulatorSet* emulators{nullptr};
  sim::SimArmConfig sim_arm;
  sim::SimFtSensorConfig sim_ft;
  sim::SimHandConfig sim_hand;
  sim::SimGloveConfig sim_glove;
};

/// A device built from a URI. Members are destroyed bottom-up: the driver first (it talks to
/// the emulator), then the emulator (it reads the twin), then the twin.
struct DeviceInstance {
  std::unique_ptr<drivers::Device> twin;     ///< --emulate: the simulated device behind the wire
  std::unique_ptr<EmulatorHandle> emulator;  ///< --emulate: its wire emulator
  std::unique_ptr<drivers::Device> driver;   ///< the real driver
  drivers::Arm* arm{nullptr};                ///< the driver, typed by its kind
  drivers::FtSensor* ft{nullptr};
  drivers::Hand* hand{nullptr};
  drivers::Glove* glove{nullptr};

  DeviceInstance();
  DeviceInstance(DeviceInstance&&) noexcept;
  DeviceInstance& operator=(DeviceInstance&&) noexcept;
  ~DeviceInstance();
};

/// A figure a driver counted on its wire ("ft_records"), for the run's report.
struct WireFigure {
  std::string name;
  double value{0.0};
  std::string unit;
};

using MakeDevice = DeviceInstance (*)(const DeviceContext& context);
using BenchRoutine = int (*)(const std::string& uri, const bench::BenchOptions& options,
                             std::ostream& out, std::ostream& err);
using WireFigures = void (*)(const drivers::Device& driver, std::vector<WireFigure>& out);
class ServedDevice;
class StandaloneEmulators;
/// `hil emulate URI`: the device's standalone emulator in `host`'s world (standalone.hpp).
/// Throws DeviceError naming the part of the URI that is wrong.
using ServeDevice = std::unique_ptr<ServedDevice> (*)(const std::string& uri,
                                                      StandaloneEmulators& host);

struct DeviceEntry {
  std::string_view scheme;  ///< lowercase, without "://"
  DeviceKind kind;
  std::string_view description;  ///< "OnRobot HEX-E F/T sensor, RDT over UDP"
  std::string_view form;         ///< "hexe://HOST[:PORT][?rate=HZ&filter=HZ&...]"
  std::size_t channels{0};       ///< hands: the hand's channels; 0 for the other kinds
  drivers::Clocking clocking{drivers::Clocking::kBench};
  bool built{true};            ///< the driver is compiled into this build
  std::string_view not_built;  ///< why not, and what to do (when !built)
  /// Parses the URI by the driver's own rules, touching nothing: "" if good, else why.
  std::string (*validate)(std::string_view uri);
  MakeDevice make_real;  ///< the driver on its real wire
  /// The driver against its wire emulator backed by a simulated twin (--emulate). Throws
  /// DeviceError saying why where the device has none.
  MakeDevice make_emulated;
  bool has_emulator{false};           ///< make_emulated builds one (for help texts)
  BenchRoutine bench;                 ///< `hil bench URI`
  WireFigures wire_figures{nullptr};  ///< counters worth reporting after a run, or nullptr
  ServeDevice serve{nullptr};         ///< `hil emulate URI`, or nullptr where there is none
};

/// Every entry, in a fixed order (arms, F/T sensors, hands, gloves).
[[nodiscard]] std::span<const DeviceEntry> deviceRegistry() noexcept;
/// The entry of `scheme` (case-insensitive), or nullptr.
[[nodiscard]] const DeviceEntry* findDevice(std::string_view scheme) noexcept;
/// The entry of `uri`'s scheme, or nullptr (also for text that is not scheme://...).
[[nodiscard]] const DeviceEntry* findDeviceForUri(std::string_view uri);
/// The schemes of one kind, in registry order.
[[nodiscard]] std::vector<std::string_view> schemesOf(DeviceKind kind);
/// "hexe://, netft://" style lists for messages and help: entries of `kind` (all kinds when
/// nullptr), only those with an emulator when `emulated_only`.
[[nodiscard]] std::string schemeList(const DeviceKind* kind, bool emulated_only = false);

/// Test seam: while it lives, `scheme`'s entry builds its devices with these factories and
/// counts as built. The tests put the FCI driver over the libfranka stand-in here (the real
/// driver needs libfranka, which this machine cannot have); nothing in hil itself uses it. One
/// per scheme at a time (up to four schemes); set up and torn down off any run.
class ScopedFactoryOverride {
 public:
  ScopedFactoryOverride(std::string_view scheme, MakeDevice make_real, MakeDevice make_emulated);
  ~ScopedFactoryOverride();
  ScopedFactoryOverride(const ScopedFactoryOverride&) = delete;
  ScopedFactoryOverride& operator=(const ScopedFactoryOverride&) = delete;

 private:
  std::size_t slot_{0};
};

/// `hil bench URI`: the entry's routine; exit 2 with a message for an unknown scheme or a
/// `--move` on a device that is not an arm.
int runDeviceBench(const std::string& uri, const bench::BenchOptions& options, std::ostream& out,
                   std::ostream& err);

}  // namespace hil::devices
