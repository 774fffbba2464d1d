// Standalone device emulators: what `hil emulate URI...` serves. Each URI becomes a simulated
// device on a fixed mount in one Bullet world, behind its real wire protocol, in this process
// and for as long as it runs, so that `hil bench URI` (or a scenario) in another process drives
// the real driver against it exactly as against the device: the rehearsal of benching one.
//
//   hexe://ADDR[:PORT][?...]  RdtEmulator (pumped) bound at ADDR:PORT (127.0.0.0/8 only; PORT
//   netft://ADDR[:PORT][?...] defaults to RDT's 49152; 0 = an ephemeral port, printed), its
//                             samples a SimFtSensor's at the arm's wrist (SimFtSampleSource);
//                             the URI's rate, filter and counts as `hil run --emulate` takes them.
//   fci://ADDR                the arm itself as a SimArm behind FCI protocol 5 (FciServer,
//                             pumped): TCP ADDR:1337 (127.0.0.0/8 only; libfranka knows no
//                             other port) and the 1 kHz UDP stream; the arm leaves its brakes
//                             while a motion runs. One fci:// per arm.
//   svh://                    SvhEmulator (pumped) on a new pseudo-terminal (its path printed),
//                             the channels a SimHand (SVH, 9 channels) on the arm through
//                             SimHandChannelPhysics, so the driver homes against hard stops.
//   smp+unix://PATH[?module=N]  a SOCK_SEQPACKET Unix socket listening at PATH (module default
//                             12); each host that connects gets an SmpEmulator (pumped) on its
//                             connection whose modules are a SimHand (SIH, 5 channels) on the
//                             arm (SimHandModulePhysics), referenced at start as the SimHand is.
//                             One host at a time: a new connection replaces the previous one
//                             (whose driver sees the transport closed), as a second RDT start
//                             redirects a stream. A stale socket file at PATH (nobody listens)
//                             is removed; any other file there is refused, never removed.
//
// The world: one arm (by default the Panda of fixtures/urdf/panda_ft_hand.urdf, or the arm
// `arm` of a world file) held in its start posture by its brakes (2 x tau_max per joint, as a
// SimArm's), every device on it. So an F/T sensor at rest reads the weight of what is beyond it
// (panda_ft_hand: the 1 kg hand, straight down the sensor's z in the ready pose) plus the
// configured bias and noise; hands move their simulated fingers in free air.
//
// Time: step() is one 1 ms cycle: every device's beforeStep (an SMP host's commands reach the
// simulated hand before the physics use them), World::step(), every device's afterStep (each
// emulator pumped at the world's time: requests answered, records and states due sent). The
// caller paces step() at 1 kHz against absolute wall-clock deadlines (hil/cli/emulate_command),
// so the world's time is the wall clock's since the start and the drivers' wall-clock timeouts
// see a device. Everything runs in the caller's thread; accepting an SMP host allocates (once
// per connection; this process has no control loop of its own to protect).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "controllers/device_types.hpp"

namespace hil::sim {
class World;
}

namespace hil::devices {

struct StandaloneOptions {
  /// A single-arm URDF (relative to the working directory); used when world_file is empty.
  std::string urdf_path{"fixtures/urdf/panda_ft_hand.urdf"};
  std::string world_file;  ///< a world file (fixtures/worlds/*.yaml) instead of the URDF
  /// "avatar" or "operator": only that station's part of the world file (sim::stationWorld),
  /// as the bench builds it; empty: the whole file.
  std::string station;
  /// The arm the devices are mounted on, by its scoped base link ("avatar/right_panda_link0");
  /// empty: the world's first arm.
  std::string arm_base_link;
  std::array<double, 6> ft_bias{};  ///< F/T sensors' bias [N, N, N, Nm, Nm, Nm]
  double ft_force_noise{0.05};      ///< per axis [N] (SimFtSensor's default)
  double ft_torque_noise{0.002};    ///< per axis [Nm]
  std::uint64_t seed{1};            ///< noise seeds: seed + i for the i-th device
};

/// One served device: its simulated twin and its wire emulator.
class ServedDevice {
 public:
  virtual ~ServedDevice() = default;
  /// What a host connects to, one line: "hexe: 127.0.0.1:40123", "svh: /dev/pts/3".
  [[nodiscard]] virtual std::string endpoint() const = 0;
  /// Before the physics step at `t` [ns of world time]: commands reach the twin.
  virtual void beforeStep(controllers::TimeNs /*t*/) noexcept {}
  /// After it: the emulator answers and sends what is due at `t`.
  virtual void afterStep(controllers::TimeNs t) noexcept = 0;
  /// Figures for the exit message ("1234 records sent"); may be empty.
  [[nodiscard]] virtual std::string summary() const { return {}; }
  /// The URI a scenario gives the device's real driver to reach it ("hexe://127.0.0.2:49152",
  /// "svh:///dev/pts/3", "smp+unix://PATH?module=12", "fci://127.0.0.2").
  [[nodiscard]] virtual std::string hostUri() const = 0;
  /// The scoped base link of the arm it is mounted on.
  [[nodiscard]] const std::string& armBaseLink() const noexcept { return arm_base_link_; }
  void setArmBaseLink(std::string link) { arm_base_link_ = std::move(link); }

 private:
  std::string arm_base_link_;
};

class StandaloneEmulators {
 public:
  /// Builds the world and brakes the arm. @throws DeviceError naming the file or the arm.
  explicit StandaloneEmulators(StandaloneOptions options);
  ~StandaloneEmulators();
  StandaloneEmulators(const StandaloneEmulators&) = delete;
  StandaloneEmulators& operator=(const StandaloneEmulators&) = delete;

  /// Starts serving `uri` (the registry entry's serve routine). @throws DeviceError
  /// "'URI': <the part that is wrong and why>" for an unknown scheme, a scheme without a
  /// standalone emulator, a bad URI or an address that is not loopback; std::runtime_error when
  /// the emulator cannot start (a port taken).
  void serve(const std::string& uri);
  /// The same on the arm whose scoped base link is `arm_base_link` ("avatar/left_panda_link0").
  /// @throws DeviceError naming the arm when the world has none by that link.
  void serve(const std::string& uri, const std::string& arm_base_link);
  /// One 1 ms cycle (file comment). Real-time but for accepting an SMP host.
  void step() noexcept;

  [[nodiscard]] sim::World& world() noexcept { return *world_; }
  [[nodiscard]] const StandaloneOptions& options() const noexcept { return options_; }
  /// The scoped base link of the arm the devices are mounted on.
  [[nodiscard]] const std::string& armBaseLink() const noexcept { return arm_base_link_; }
  /// The next device's seed (options().seed + the devices served so far).
  [[nodiscard]] std::uint64_t nextSeed() const noexcept { return options_.seed + devices_.size(); }
  [[nodiscard]] const std::vector<std::unique_ptr<ServedDevice>>& devices() const noexcept {
    return devices_;
  }

 private:
  StandaloneOptions options_;
  std::unique_ptr<sim::World> world_;
  std::string arm_base_link_;
  std::vector<std::unique_ptr<ServedDevice>> devices_;
};

/// Serves every device of a station, each behind its own protocol on its own side's arm: the
/// arms over FCI (right 127.0.0.2, left 127.0.0.3: TCP 1337 each), the wrist sensors over RDT
/// (hexe://, port 49152 on the same addresses), the right hand (SVH) on a new pseudo-terminal,
/// the left hand (SIH) over SMP on a Unix socket at `smp_socket_path` (module 12). The host must
/// have been built with options().station set to that station (its arms are
/// "<station>/<side>_panda_link0"). Returns the line to print: "stations: " and the YAML flow
/// mapping a scenario's `stations:` takes to use them, {STATION: {arms: {...}, ft: {...},
/// hands: {...}}}. @throws DeviceError (no such station, an arm missing) or what serve throws.
[[nodiscard]] std::string serveStation(StandaloneEmulators& host,
                                       const std::string& smp_socket_path);

// The serve routines of the registry's entries (registry.hpp, DeviceEntry::serve). Each parses
// the URI by its driver's rules plus the emulator's (loopback only; no path for svh://) and
// throws DeviceError naming the part that is wrong.
[[nodiscard]] std::unique_ptr<ServedDevice> serveRdt(const std::string& uri,
                                                     StandaloneEmulators& host);
[[nodiscard]] std::unique_ptr<ServedDevice> serveFci(const std::string& uri,
                                                     StandaloneEmulators& host);
[[nodiscard]] std::unique_ptr<ServedDevice> serveSvhPty(const std::string& uri,
                                                        StandaloneEmulators& host);
[[nodiscard]] std::unique_ptr<ServedDevice> serveSmpUnix(const std::string& uri,
                                                         StandaloneEmulators& host);

}  // namespace hil::devices
