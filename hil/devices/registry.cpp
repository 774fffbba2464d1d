#include "hil/devices/registry.hpp"

#include <linux/can.h>
#include <net/if.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <ostream>

#include "drivers/device_uri.hpp"
#include "drivers/fci/fci_uri.hpp"
#include "drivers/optional_drivers.hpp"
#include "drivers/rdt/rdt_emulator.hpp"
#include "drivers/rdt/rdt_ft_sensor.hpp"
#include "drivers/rdt/rdt_protocol.hpp"
#include "drivers/senseglove/senseglove_uri.hpp"
#ifdef HIL_HAVE_FRANKA
#include "drivers/fci/franka_api.hpp"
#endif
#ifdef HIL_HAVE_SGCORE
#include "drivers/senseglove/sgcore_api.hpp"
#endif
#include "drivers/sim/world.hpp"
#include "drivers/smp/smp_emulator.hpp"
#include "drivers/smp/smp_hand.hpp"
#include "drivers/svh/svh_hand.hpp"
#include "drivers/svh/svh_uri.hpp"
#include "hil/bench/bench.hpp"
#include "hil/devices/emulation.hpp"
#include "hil/devices/fci_emulated.hpp"
#include "hil/devices/standalone.hpp"

namespace hil::devices {

DeviceInstance::DeviceInstance() = default;
DeviceInstance::DeviceInstance(DeviceInstance&&) noexcept = default;
DeviceInstance& DeviceInstance::operator=(DeviceInstance&&) noexcept = default;
DeviceInstance::~DeviceInstance() = default;

namespace {

[[noreturn]] void refuse(const DeviceContext& c, const std::string& why) {
  throw DeviceError(c.what + ": " + why);
}

// --- FCI arms --------------------------------------------------------------------------------

std::string validateFci(std::string_view uri) { return drivers::fci::parseFciUri(uri).error; }

#ifdef HIL_HAVE_FRANKA
/// The FCI driver for `uri` into `d`. Self-clocked: the engine runs it on the real-time runtime,
/// its station stepping inside libfranka's callback on the arm's own loop thread
/// (hil/engine/realtime.cpp). Constructing it opens nothing; configure() connects.
DeviceInstance withFciDriver(DeviceInstance d, const std::string& name, const std::string& uri) {
  auto arm =
      std::make_unique<drivers::fci::FciArm>(name, drivers::fci::FciArmConfig{uri, std::nullopt});
  d.arm = arm.get();
  d.driver = std::move(arm);
  return d;
}
#endif

DeviceInstance makeFci(const DeviceContext& c) {
  if (const std::string why = validateFci(c.uri); !why.empty()) refuse(c, why);
  if (!drivers::kFciDriverBuilt) refuse(c, drivers::kFciNotBuilt);
#ifdef HIL_HAVE_FRANKA
  return withFciDriver(DeviceInstance{}, c.name, c.uri);
#else
  refuse(c, drivers::kFciNotBuilt);
#endif
}

DeviceInstance makeFciEmulated(const DeviceContext& c) {
  if (const std::string why = validateFci(c.uri); !why.empty()) refuse(c, why);
  if (!drivers::kFciDriverBuilt) refuse(c, drivers::kFciNotBuilt);
#ifdef HIL_HAVE_FRANKA
  // The simulated Panda behind the FCI server in this process, the real driver over libfranka
  // connecting to it (fci_emulated.hpp). hil check builds nothing that opens a port.
  if (!c.open) return makeFci(c);
  std::string uri;
  DeviceInstance d = serveFciInProcess(c, uri);
  return withFciDriver(std::move(d), c.name, uri);
#else
  refuse(c, drivers::kFciNotBuilt);
#endif
}

// --- F/T sensors over RDT --------------------------------------------------------------------

std::string validateRdt(std::string_view uri) { return drivers::rdt::parseUri(uri).error; }

DeviceInstance rdtDriver(const DeviceContext& c, const std::string& uri) {
  drivers::RdtFtSensorConfig cfg;
  cfg.uri = uri;
  DeviceInstance d;
  auto sensor = std::make_unique<drivers::RdtFtSensor>(c.name, cfg);
  d.ft = sensor.get();
  d.driver = std::move(sensor);
  return d;
}

DeviceInstance makeRdt(const DeviceContext& c) {
  if (const std::string why = validateRdt(c.uri); !why.empty()) refuse(c, why);
  return rdtDriver(c, c.uri);
}

/// The driver against an RdtEmulator whose samples are a simulated sensor's of the world.
DeviceInstance makeRdtEmulated(const DeviceContext& c) {
  const drivers::rdt::UriParse parsed = drivers::rdt::parseUri(c.uri);
  if (!parsed.ok) refuse(c, parsed.error);
  if (!c.open) return rdtDriver(c, c.uri);
  const drivers::rdt::Endpoint& ep = parsed.endpoint;
  // The URI's rate and filter are the sensor's settings: the simulated sensor samples and
  // filters so, and the emulator passes its samples through (one filter, not two).
  sim::SimFtSensorConfig twin_cfg = c.sim_ft;
  if (ep.rate_hz) twin_cfg.period = controllers::kNsPerSecond / *ep.rate_hz;
  if (ep.filter) {
    const double fc = drivers::rdt::cutoffHz(*ep.filter);
    twin_cfg.cutoff_hz = fc > 0.0 ? fc : 1e12;  // "none": no low-pass (alpha = 1 - 1e-10)
  }
  auto twin = std::make_unique<sim::SimFtSensor>(*c.world, c.name + " (emulated)", twin_cfg);
  drivers::rdt::RdtEmulatorConfig ec;
  ec.pumped = true;
  ec.scaling = ep.scaling;
  ec.rate_hz = static_cast<std::uint32_t>(controllers::kNsPerSecond / twin_cfg.period);
  ec.source_filters = true;
  ec.sample_source = SimFtSampleSource(*twin, *c.world);
  const bool literal = isLiteralLoopback(ep.host);
  ec.port = literal ? ep.port : 0;
  std::unique_ptr<drivers::rdt::RdtEmulator> emulator;
  try {
    emulator = std::make_unique<drivers::rdt::RdtEmulator>(std::move(ec));
  } catch (const std::exception& e) {
    refuse(c, std::string("--emulate: ") + e.what());
  }
  const std::string uri = literal ? c.uri : withLoopbackAuthority(c.uri, emulator->port());
  c.emulators->add(*emulator);
  DeviceInstance d = rdtDriver(c, uri);
  d.twin = std::move(twin);
  d.emulator = std::make_unique<OwnedEmulator<drivers::rdt::RdtEmulator>>(std::move(emulator));
  return d;
}

void rdtFigures(const drivers::Device& driver, std::vector<WireFigure>& out) {
  const auto* rdt = dynamic_cast<const drivers::RdtFtSensor*>(&driver);
  if (!rdt) return;
  const drivers::RdtCounters& c = rdt->counters();
  out.push_back({"ft_records", static_cast<double>(c.received), "records"});
  out.push_back({"ft_lost", static_cast<double>(c.lost), "records"});
  out.push_back({"ft_malformed", static_cast<double>(c.malformed + c.stale), "datagrams"});
  out.push_back({"ft_restarts", static_cast<double>(c.restarts), "requests"});
}

// --- the SVH over serial ---------------------------------------------------------------------

std::string validateSvh(std::string_view uri) { return drivers::svh::parseSvhUri(uri).error; }

DeviceInstance svhDriver(const DeviceContext& c, drivers::SvhHandConfig cfg) {
  DeviceInstance d;
  auto hand = std::make_unique<drivers::SvhHand>(c.name, std::move(cfg));
  d.hand = hand.get();
  d.driver = std::move(hand);
  return d;
}

DeviceInstance makeSvh(const DeviceContext& c) {
  if (const std::string why = validateSvh(c.uri); !why.empty()) refuse(c, why);
  drivers::SvhHandConfig cfg;
  cfg.uri = c.uri;
  return svhDriver(c, std::move(cfg));
}

/// The simulated hand of kind `kind` behind an emulated hand's wire, from the slot's `sim` hand.
std::unique_ptr<sim::SimHand> handTwin(const DeviceContext& c, sim::SimHandConfig::Kind kind) {
  sim::SimHandConfig twin_cfg = c.sim_hand;
  twin_cfg.kind = kind;
  return std::make_unique<sim::SimHand>(*c.world, c.name + " (emulated)", twin_cfg);
}

/// An emulated hand as the bench owns it: the driver `d`, its emulator (pumped by the bench)
/// and the twin the emulator reads, destroyed in that order.
template <typename Emulator>
DeviceInstance withHandEmulator(const DeviceContext& c, DeviceInstance d,
                                std::unique_ptr<sim::SimHand> twin,
                                std::unique_ptr<Emulator> emulator) {
  c.emulators->add(*emulator);
  d.twin = std::move(twin);
  d.emulator = std::make_unique<OwnedEmulator<Emulator>>(std::move(emulator));
  return d;
}

/// The driver against an SvhEmulator on a pseudo-terminal, its channels moved by a simulated
/// SVH. The scenario's device path is replaced by the emulator's pty. The driver homes at
/// configure, before the world moves: the channel physics model the channels themselves while
/// it stands still and end where the twin starts, at its idle positions (emulation.hpp).
DeviceInstance makeSvhEmulated(const DeviceContext& c) {
  if (const std::string why = validateSvh(c.uri); !why.empty()) refuse(c, why);
  drivers::SvhHandConfig cfg;
  cfg.uri = c.uri;
  if (!c.open) return svhDriver(c, std::move(cfg));
  auto twin = handTwin(c, sim::SimHandConfig::Kind::kSvh);
  drivers::svh::SvhEmulatorConfig ec;
  ec.pumped = true;
  ec.physics = std::make_unique<SimHandChannelPhysics>(*twin, *c.world);
  auto emulator = std::make_unique<drivers::svh::SvhEmulator>(std::move(ec));
  cfg.uri = "svh://" + emulator->slavePath();
  // The driver's frame rate limit and its feedback polls run on the wall clock (emulation.hpp):
  // the station's 100 Hz hand period keeps the serial line's budget in simulated time, and
  // every target frame is answered with the feedback, so a poll would only add a reply whose
  // timing is the wall clock's (and a run's recording must not depend on it). One comes when
  // nothing was sent for the whole timeout, as before the driver would give up.
  cfg.min_command_interval = 0;
  cfg.feedback_poll_interval = cfg.timeout / 2;
  return withHandEmulator(c, svhDriver(c, std::move(cfg)), std::move(twin), std::move(emulator));
}

// --- hands of SMP modules over SocketCAN -----------------------------------------------------

std::string validateSmp(std::string_view uri) {
  return drivers::smp::parseHandUri(uri, drivers::smp::kSihChannels).error;
}

/// A probe, not the device: SocketCAN must exist here, and the interface.
void checkSocketCan(const DeviceContext& c, const std::string& interface) {
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) {
    const int err = errno;
    refuse(c, std::string("this kernel has no CAN sockets (socket(PF_CAN, SOCK_RAW, CAN_RAW): ") +
                  std::strerror(err) + "), so '" + c.uri +
                  "' cannot reach a bus here; run with `hil run --emulate` to put the SMP "
                  "emulator, backed by the simulated hand, behind the driver on a socket pair, "
                  "or use sim for this hand");
  }
  ::close(fd);
  if (::if_nametoindex(interface.c_str()) == 0) {
    refuse(c, "no CAN interface '" + interface +
                  "' on this machine (bring it up, or run with `hil run --emulate`)");
  }
}

DeviceInstance smpDriver(const DeviceContext& c, drivers::SmpHandConfig cfg) {
  DeviceInstance d;
  auto hand = std::make_unique<drivers::SmpHand>(c.name, std::move(cfg));
  d.hand = hand.get();
  d.driver = std::move(hand);
  return d;
}

DeviceInstance makeSmp(const DeviceContext& c) {
  const drivers::smp::HandUriParse parsed =
      drivers::smp::parseHandUri(c.uri, drivers::smp::kSihChannels);
  if (!parsed.ok) refuse(c, parsed.error);
  // A Unix socket is a path the driver connects to at configure (`hil emulate smp+unix://`).
  if (parsed.uri.transport == drivers::smp::HandUri::Transport::kCan) {
    checkSocketCan(c, parsed.uri.interface);
  }
  drivers::SmpHandConfig cfg;
  cfg.uri = c.uri;
  return smpDriver(c, std::move(cfg));
}

/// The driver against an SmpEmulator over a socket pair, its modules moved by a simulated SIH.
DeviceInstance makeSmpEmulated(const DeviceContext& c) {
  const drivers::smp::HandUriParse parsed =
      drivers::smp::parseHandUri(c.uri, drivers::smp::kSihChannels);
  if (!parsed.ok) refuse(c, parsed.error);
  drivers::SmpHandConfig cfg;
  cfg.uri = c.uri;
  if (!c.open) return smpDriver(c, std::move(cfg));
  // An SMP hand is an SIH (5 modules) whichever side it is on.
  auto twin = handTwin(c, sim::SimHandConfig::Kind::kSih);
  drivers::smp::SmpEmulatorConfig ec;
  ec.pumped = true;
  ec.first_module = parsed.uri.first_module;
  ec.modules = drivers::smp::kSihChannels;
  ec.referenced_at_start = true;  // the simulated hand homes at configure
  ec.current_limit_A = drivers::smp::kSihChannelSpecs[0].current_limit_A;
  ec.physics = std::make_unique<SimHandModulePhysics>(*twin, *c.world);
  auto emulator = std::make_unique<drivers::smp::SmpEmulator>(std::move(ec));
  cfg.transport_fd = emulator->takeHostFd();
  // The driver's rate limit runs on the wall clock (emulation.hpp): the station's 100 Hz hand
  // period keeps the bus budget in simulated time.
  cfg.min_command_interval = 0;
  return withHandEmulator(c, smpDriver(c, std::move(cfg)), std::move(twin), std::move(emulator));
}

void smpFigures(const drivers::Device& driver, std::vector<WireFigure>& out) {
  const auto* smp = dynamic_cast<const drivers::SmpHand*>(&driver);
  if (!smp) return;
  const drivers::SmpCounters& c = smp->counters();
  out.push_back({"hand_states", static_cast<double>(c.states), "states"});
  out.push_back({"hand_moves", static_cast<double>(c.move_replies), "replies"});
  out.push_back({"hand_restarts", static_cast<double>(c.restarts), "requests"});
}

// --- SenseGlove ------------------------------------------------------------------------------

std::string validateGlove(std::string_view uri) {
  return drivers::senseglove::parseGloveUri(uri).error;
}

DeviceInstance makeGlove(const DeviceContext& c) {
  if (const std::string why = validateGlove(c.uri); !why.empty()) refuse(c, why);
  if (!drivers::kSenseGloveDriverBuilt) refuse(c, drivers::kSenseGloveNotBuilt);
#ifdef HIL_HAVE_SGCORE
  // Bench-clocked: the operator station reads its newest sample every cycle; the driver's
  // worker talks to SenseCom. Its sample age is judged on the wall clock: a glove whose data
  // stop is disconnected after 80 ms, which keeps a vanished glove's report (and the
  // station's safe state: no hand command, brakes released) inside 100 ms.
  drivers::senseglove::SenseGloveConfig cfg;
  cfg.uri = c.uri;
  cfg.timeout = 80'000'000;  // [ns]; SenseCom updates at 60 Hz or more
  DeviceInstance d;
  auto glove = std::make_unique<drivers::senseglove::SenseGloveDriver>(c.name, cfg);
  d.glove = glove.get();
  d.driver = std::move(glove);
  return d;
#else
  refuse(c, drivers::kSenseGloveNotBuilt);
#endif
}

DeviceInstance makeGloveEmulated(const DeviceContext& c) {
  if (const std::string why = validateGlove(c.uri); !why.empty()) refuse(c, why);
  refuse(c,
         "senseglove:// has no wire emulator (SGCore reads SenseCom's shared memory, not a wire "
         "the bench could serve); use sim for this glove");
}

const DeviceEntry kRegistry[] = {
    {"fci", DeviceKind::kArm, "Franka Emika Panda over FCI (libfranka 0.9)",
     "fci://HOST[?realtime=enforce|ignore&limit_rate=on|off&cutoff_hz=HZ]", 0,
     drivers::Clocking::kSelf, drivers::kFciDriverBuilt, drivers::kFciNotBuilt, validateFci,
     makeFci, makeFciEmulated, false, bench::benchArm, nullptr, serveFci},
    {"hexe", DeviceKind::kFt, "OnRobot HEX-E/H F/T sensor, RDT over UDP",
     "hexe://HOST[:PORT][?rate=HZ&filter=HZ&counts_per_force=C&counts_per_torque=C&timeout_ms=MS]",
     0, drivers::Clocking::kBench, true, "", validateRdt, makeRdt, makeRdtEmulated, true,
     bench::benchFt, rdtFigures, serveRdt},
    {"netft", DeviceKind::kFt, "ATI Net F/T sensor, RDT over UDP",
     "netft://HOST[:PORT][?rate=HZ&filter=HZ&counts_per_force=C&counts_per_torque=C&timeout_ms=MS]",
     0, drivers::Clocking::kBench, true, "", validateRdt, makeRdt, makeRdtEmulated, true,
     bench::benchFt, rdtFigures, serveRdt},
    {"svh", DeviceKind::kHand, "Schunk SVH five-finger hand over serial", "svh:///dev/ttyUSBn", 9,
     drivers::Clocking::kBench, true, "", validateSvh, makeSvh, makeSvhEmulated, true,
     bench::benchSvh, nullptr, serveSvhPty},
    {"smp+can", DeviceKind::kHand, "Schunk SIH hand of SMP modules over SocketCAN",
     "smp+can://INTERFACE?module=ID[&period_ms=P&timeout_ms=T]", drivers::smp::kSihChannels,
     drivers::Clocking::kBench, true, "", validateSmp, makeSmp, makeSmpEmulated, true,
     bench::benchSmp, smpFigures, nullptr},
    {"smp+unix", DeviceKind::kHand,
     "Schunk SIH hand of SMP modules, CAN frames over a Unix SOCK_SEQPACKET socket (hil emulate)",
     "smp+unix://PATH?module=ID[&period_ms=P&timeout_ms=T]", drivers::smp::kSihChannels,
     drivers::Clocking::kBench, true, "", validateSmp, makeSmp, makeSmpEmulated, true,
     bench::benchSmp, smpFigures, serveSmpUnix},
    {"senseglove", DeviceKind::kGlove, "SenseGlove DK1 over SGCore",
     "senseglove://right|left[?port=/dev/ttyACMn]", 0, drivers::Clocking::kBench,
     drivers::kSenseGloveDriverBuilt, drivers::kSenseGloveNotBuilt, validateGlove, makeGlove,
     makeGloveEmulated, false, bench::benchGlove, nullptr, nullptr},
};

}  // namespace

std::span<const DeviceEntry> deviceRegistry() noexcept { return kRegistry; }

namespace {
// The ScopedFactoryOverrides' entries (tests only): one per scheme at a time.
constexpr std::size_t kMaxOverrides = 4;
std::array<DeviceEntry, kMaxOverrides> g_overrides{};
std::array<bool, kMaxOverrides> g_override_active{};

const DeviceEntry* overrideOf(std::string_view scheme) noexcept {
  for (std::size_t i = 0; i < kMaxOverrides; ++i) {
    if (g_override_active[i] && g_overrides[i].scheme == scheme) return &g_overrides[i];
  }
  return nullptr;
}
}  // namespace

ScopedFactoryOverride::ScopedFactoryOverride(std::string_view scheme, MakeDevice make_real,
                                             MakeDevice make_emulated) {
  const DeviceEntry* e = findDevice(scheme);
  std::size_t free = kMaxOverrides;
  for (std::size_t i = 0; i < kMaxOverrides; ++i) {
    if (!g_override_active[i] && free == kMaxOverrides) free = i;
  }
  if (!e || overrideOf(e->scheme) || free == kMaxOverrides) {
    throw std::logic_error("ScopedFactoryOverride: bad use");
  }
  DeviceEntry& o = g_overrides[free];
  o = *e;
  o.built = true;
  o.make_real = make_real;
  o.make_emulated = make_emulated;
  o.has_emulator = make_emulated != nullptr;
  g_override_active[free] = true;
  slot_ = free;
}

ScopedFactoryOverride::~ScopedFactoryOverride() { g_override_active[slot_] = false; }

const DeviceEntry* findDevice(std::string_view scheme) noexcept {
  for (const DeviceEntry& e : kRegistry) {
    if (e.scheme.size() != scheme.size()) continue;
    bool same = true;
    for (std::size_t i = 0; i < scheme.size() && same; ++i) {
      const char c = scheme[i];
      same = (c >= 'A' && c <= 'Z' ? static_cast<char>(c - 'A' + 'a') : c) == e.scheme[i];
    }
    if (same) {
      const DeviceEntry* o = overrideOf(e.scheme);
      return o ? o : &e;
    }
  }
  return nullptr;
}

const DeviceEntry* findDeviceForUri(std::string_view uri) {
  const std::string scheme = drivers::uriScheme(uri);
  return scheme.empty() ? nullptr : findDevice(scheme);
}

std::vector<std::string_view> schemesOf(DeviceKind kind) {
  std::vector<std::string_view> out;
  for (const DeviceEntry& e : kRegistry) {
    if (e.kind == kind) out.push_back(e.scheme);
  }
  return out;
}

std::string schemeList(const DeviceKind* kind, bool emulated_only) {
  std::string out;
  for (const DeviceEntry& e : kRegistry) {
    if ((kind && e.kind != *kind) || (emulated_only && !e.has_emulator)) continue;
    if (!out.empty()) out += ", ";
    out += std::string(e.scheme) + "://";
  }
  return out;
}

int runDeviceBench(const std::string& uri, const bench::BenchOptions& options, std::ostream& out,
                   std::ostream& err) {
  try {
    const DeviceEntry* entry = findDeviceForUri(uri);
    if (!entry) {
      err << "hil: bench: unknown device URI '" << uri << "' (expected " << schemeList(nullptr)
          << ")\n";
      return 2;
    }
    if (options.arm_move && entry->kind != DeviceKind::kArm) {
      const DeviceKind arm = DeviceKind::kArm;
      err << "hil: bench: --move is for arms (" << schemeList(&arm) << "); '" << uri
          << "' is not one\n";
      return 2;
    }
    return entry->bench(uri, options, out, err);
  } catch (const std::exception& e) {
    err << "hil: bench: " << uri << ": " << e.what() << '\n';
    return 2;
  }
}

}  // namespace hil::devices
